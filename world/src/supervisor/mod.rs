//! The supervisor of `tether-world run`: a small parent that runs the world engine as its
//! child and records the run when the engine dies.
//!
//! The parent re-executes its own binary with the same arguments (and the same `argv[0]`,
//! so `world.json` records the same command line); the child, told apart by the
//! [`ENGINE_FD`] environment variable, is today's `run` unchanged. The parent:
//!
//! - is a child subreaper (`PR_SET_CHILD_SUBREAPER`), so agents orphaned by a dead engine
//!   become its children, to be stopped and reaped;
//! - gives the engine `PR_SET_PDEATHSIG` = SIGKILL, so a killed supervisor leaves a world
//!   that dies as a killed world always did (its agents exit by themselves, the next world
//!   cleans its files);
//! - sleeps in `waitpid` on the engine; its output, stdin and exit code pass through
//!   unchanged when the engine exits by itself;
//! - ignores a Ctrl-C (or a hangup) from the terminal: the engine, in the same process
//!   group, gets its own and stops the run; and passes a SIGINT, SIGTERM or SIGHUP sent to
//!   it alone (`kill PID`, `timeout`, a service manager) on to the engine, which stops the
//!   run the same way ([`crate::signals`]) and exits with 128 + the signal;
//! - when the engine dies of a signal, or of a panic (exit code 101, which `run` never
//!   returns on purpose): stops every agent (SIGTERM, SIGKILL after
//!   [`GRACE`]), reaps them, removes the run's iceoryx2 files, writes the run folder's
//!   `summary.json` with the outcome `crashed` and an `end` event ([`crash`]), and exits
//!   with [`CRASHED`].
//!
//! The engine tells its supervisor, through a pipe, the run's name, its folder once
//! `world.json` is written, and each step once its rows are flushed: the last complete
//! step is then known exactly, not guessed from a file cut mid-row.

mod crash;
mod reap;

use crate::record::Watcher;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::os::fd::{FromRawFd, RawFd};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

/// The environment variable that makes `tether-world run` the engine: the number of the
/// file descriptor of the pipe to its supervisor.
pub const ENGINE_FD: &str = "TETHER_ENGINE_FD";

/// The exit code of a run whose engine died of a signal or a panic (the run folder then
/// says `crashed`).
pub const CRASHED: i32 = 4;

/// How long stopped agents get between SIGTERM and SIGKILL.
pub const GRACE: Duration = Duration::from_secs(2);

/// The engine's end of the pipe to its supervisor (unset when the run is not supervised).
static REPORT: OnceLock<Mutex<File>> = OnceLock::new();

/// The engine's pid, for the supervisor's SIGINT handler (0 before it starts).
static ENGINE: AtomicI32 = AtomicI32::new(0);

/// A stopping signal for the engine that came before it started (0: none), passed on once
/// it has.
static PENDING: AtomicI32 = AtomicI32::new(0);

/// Runs `tether-world run` under a supervisor: in the supervising parent, starts the engine
/// and returns its exit code when it is done (`Some`); in the engine, takes the pipe to the
/// supervisor and returns `None`, for the run to go on as it always did.
pub fn supervise(run: &str) -> Option<i32> {
    match std::env::var(ENGINE_FD) {
        Ok(fd) => match engine_init(&fd, run) {
            Ok(()) => None,
            Err(e) => {
                eprintln!("tether-world: {e}");
                Some(2)
            }
        },
        Err(_) => Some(parent().unwrap_or_else(|e| {
            eprintln!("tether-world: {e}");
            2
        })),
    }
}

/// In the engine: keeps the pipe's descriptor (closed on exec, so no agent holds it) and
/// reports the run's name.
fn engine_init(value: &str, run: &str) -> Result<(), SuperviseError> {
    let bad = |why: String| SuperviseError::EngineFd {
        value: value.to_string(),
        why,
    };
    let fd: RawFd = value
        .parse()
        .map_err(|_| bad("not a file descriptor number".to_string()))?;
    // SAFETY: F_SETFD on a descriptor number; an invalid one fails with EBADF.
    if fd < 3 || unsafe { libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC) } != 0 {
        return Err(bad(format!("{}", std::io::Error::last_os_error())));
    }
    // the agents and any other tether-world started from here are not engines
    std::env::remove_var(ENGINE_FD);
    // SAFETY: the descriptor is open (fcntl succeeded) and owned by this process from now.
    let file = unsafe { File::from_raw_fd(fd) };
    let _ = REPORT.set(Mutex::new(file));
    report("run", run.as_bytes());
    Ok(())
}

/// Sends one line, `key value`, to the supervisor if there is one (one `write`, atomic on
/// a pipe up to 4096 bytes).
fn report(key: &str, value: &[u8]) {
    if let Some(pipe) = REPORT.get() {
        if let Ok(mut f) = pipe.lock() {
            let line = [key.as_bytes(), b" ", value, b"\n"].concat();
            let _ = f.write_all(&line);
        }
    }
}

/// In a supervised engine, what tells the supervisor of the run folder as it fills (see
/// [`crate::record::Watcher`]); `None` when the run is not supervised.
pub fn watcher() -> Option<Box<dyn Watcher>> {
    REPORT.get().map(|_| Box::new(Pipe) as Box<dyn Watcher>)
}

/// The engine's end of the pipe to its supervisor, as a run folder's watcher.
struct Pipe;

impl Watcher for Pipe {
    /// Tells the supervisor the run folder, once `world.json` is in it. A folder whose path
    /// holds a newline is not told (the line would be misread): its run, should the engine
    /// die, is cleaned up but not recorded.
    fn folder(&mut self, dir: &Path) {
        use std::os::unix::ffi::OsStrExt;
        let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        let bytes = dir.as_os_str().as_bytes();
        if !bytes.contains(&b'\n') {
            report("dir", bytes);
        }
    }

    /// Tells the supervisor that step `step` is written whole and flushed.
    fn step(&mut self, step: u64) {
        report("step", step.to_string().as_bytes());
    }
}

/// What the engine has told its supervisor so far.
#[derive(Debug, Default, Clone)]
struct Told {
    run: Option<String>,
    dir: Option<PathBuf>,
    step: Option<u64>,
}

impl Told {
    /// Reads the pipe to its end (when every process holding its write end is gone). It
    /// never stops early, so the engine never blocks on a full pipe; a line it cannot read
    /// changes nothing.
    fn read(pipe: File) -> Self {
        use std::os::unix::ffi::OsStrExt;
        let mut told = Self::default();
        let mut reader = BufReader::new(pipe);
        let mut line = Vec::new();
        loop {
            line.clear();
            match reader.read_until(b'\n', &mut line) {
                Ok(0) => break,
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(_) => break,
            }
            let line = line.strip_suffix(b"\n").unwrap_or(&line);
            let Some(space) = line.iter().position(|&b| b == b' ') else {
                continue;
            };
            let (key, value) = (&line[..space], &line[space + 1..]);
            let text = || std::str::from_utf8(value).ok();
            match key {
                b"run" => told.run = text().map(str::to_string).or(told.run.take()),
                b"dir" => told.dir = Some(PathBuf::from(std::ffi::OsStr::from_bytes(value))),
                b"step" => told.step = text().and_then(|t| t.parse().ok()).or(told.step),
                _ => {}
            }
        }
        told
    }
}

/// The handler of SIGINT, SIGTERM and SIGHUP in the supervisor: one from the terminal (sent
/// by the kernel to the whole group, the engine included) is left to the engine; one sent
/// to the supervisor alone by a process is passed on to the engine, or kept until it has
/// started.
extern "C" fn on_signal(signal: libc::c_int, info: *mut libc::siginfo_t, _: *mut libc::c_void) {
    // SAFETY: the kernel passes a valid siginfo to an SA_SIGINFO handler; kill is
    // async-signal-safe.
    unsafe {
        if (*info).si_code == libc::SI_USER {
            match ENGINE.load(Ordering::SeqCst) {
                0 => PENDING.store(signal, Ordering::SeqCst),
                engine => {
                    libc::kill(engine, signal);
                }
            }
        }
    }
}

/// Installs [`on_signal`] for the signals that stop a run (restarting interrupted calls:
/// the supervisor's waits go on).
fn handle_signals() -> Result<(), SuperviseError> {
    for signal in crate::signals::STOPPING {
        // SAFETY: a zeroed sigaction with a handler of the SA_SIGINFO signature.
        let rc = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as *const () as usize;
            sa.sa_flags = libc::SA_SIGINFO | libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(signal, &sa, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(SuperviseError::Os(
                "cannot handle the stopping signals",
                std::io::Error::last_os_error(),
            ));
        }
    }
    Ok(())
}

/// The supervising parent: starts the engine, waits for it, and records its death.
fn parent() -> Result<i32, SuperviseError> {
    let os = |what: &'static str| SuperviseError::Os(what, std::io::Error::last_os_error());
    // SAFETY: prctl with an integer argument; it changes only this process.
    if unsafe { libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) } != 0 {
        return Err(os("cannot become the agents' subreaper"));
    }
    let mut fds = [0 as RawFd; 2];
    // SAFETY: pipe2 writes two descriptors into the array.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
        return Err(os("cannot make the pipe to the world engine"));
    }
    // SAFETY: both descriptors were just made and are owned here.
    let (read, write) = unsafe { (File::from_raw_fd(fds[0]), File::from_raw_fd(fds[1])) };
    handle_signals()?;
    let mut engine = spawn_engine(fds[1])?;
    ENGINE.store(engine.id() as i32, Ordering::SeqCst);
    let pending = PENDING.swap(0, Ordering::SeqCst);
    if pending != 0 {
        // SAFETY: a signal to our own child.
        unsafe { libc::kill(engine.id() as libc::pid_t, pending) };
    }
    drop(write);
    reap::block_sigchld()?;
    let reader = std::thread::spawn(move || Told::read(read));
    let status = engine.wait().map_err(SuperviseError::Wait)?;
    ENGINE.store(0, Ordering::SeqCst);
    let death = match (status.code(), status.signal()) {
        (Some(crash::PANIC), _) => crash::Death::Panic,
        (Some(code), _) => return Ok(code),
        (None, signal) => crash::Death::Signal(signal.unwrap_or(0)),
    };
    let stopped = reap::stop_children(GRACE);
    // every holder of the pipe is gone now: the reader has seen all the engine said
    let told = reader.join().unwrap_or_default();
    record_death(death, &told, stopped);
    Ok(CRASHED)
}

/// Starts the engine: this binary again with the same arguments, the pipe's write end
/// `pipe` its one inherited descriptor, dying with its supervisor, and the stopping signals
/// held (blocked) until it takes them itself ([`crate::signals::install`]), so none can kill
/// it while it starts.
fn spawn_engine(pipe: RawFd) -> Result<std::process::Child, SuperviseError> {
    let exe = std::env::current_exe().map_err(SuperviseError::Exe)?;
    let mut argv = std::env::args_os();
    let mut cmd = std::process::Command::new(&exe);
    if let Some(zero) = argv.next() {
        cmd.arg0(zero);
    }
    cmd.args(argv).env(ENGINE_FD, pipe.to_string());
    // SAFETY: getpid is async-signal-safe.
    let me = unsafe { libc::getpid() };
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            // the pipe's write end is the one descriptor the engine inherits
            if libc::fcntl(pipe, libc::F_SETFD, 0) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // a killed supervisor takes the engine with it; if it is already gone, so is
            // the engine
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL, 0, 0, 0);
            if libc::getppid() != me {
                libc::raise(libc::SIGKILL);
            }
            let mut held: libc::sigset_t = std::mem::zeroed();
            libc::sigemptyset(&mut held);
            for signal in crate::signals::STOPPING {
                libc::sigaddset(&mut held, signal);
            }
            libc::sigprocmask(libc::SIG_SETMASK, &held, std::ptr::null_mut());
            Ok(())
        });
    }
    cmd.spawn().map_err(|source| SuperviseError::Spawn {
        exe: exe.display().to_string(),
        source,
    })
}

/// After the engine's `death`: removes the run's iceoryx2 files, completes its folder as
/// `crashed` (if it had one), and says so on stderr; `stopped` agents were stopped.
fn record_death(death: crash::Death, told: &Told, stopped: usize) {
    let removed = told.run.as_deref().map_or(0, |run| {
        tether_common::ipc::remove_run_files(run).unwrap_or(0)
    });
    let name = death.name();
    let after = told.step.map_or_else(
        || "before its first step".to_string(),
        |s| format!("after step {s}"),
    );
    let record = match &told.dir {
        Some(dir) => match crash::record(dir, told.step, death) {
            Ok(()) => format!("{} records the run as crashed", dir.display()),
            Err(e) => format!("the run folder could not be completed: {e}"),
        },
        None => "no run folder was written yet".to_string(),
    };
    eprintln!(
        "tether-world: the world engine died of {name} {after}; {stopped} agent processes \
         stopped, {removed} iceoryx2 files removed; {record}"
    );
}

/// Why the supervisor could not run its engine.
#[derive(Debug, thiserror::Error)]
pub enum SuperviseError {
    /// The pipe's descriptor the engine was given is not one.
    #[error("{ENGINE_FD}={value:?}: {why}")]
    EngineFd {
        /// The variable's value.
        value: String,
        /// What is wrong with it.
        why: String,
    },
    /// A system call of the supervisor failed.
    #[error("{0}: {1}")]
    Os(&'static str, #[source] std::io::Error),
    /// This binary cannot be found to start the engine.
    #[error("cannot find the tether-world binary to start the engine: {0}")]
    Exe(#[source] std::io::Error),
    /// The engine would not start.
    #[error("cannot start the world engine {exe}: {source}")]
    Spawn {
        /// The binary.
        exe: String,
        /// Why.
        source: std::io::Error,
    },
    /// Waiting for the engine failed.
    #[error("cannot wait for the world engine: {0}")]
    Wait(#[source] std::io::Error),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_supervisor_keeps_the_last_of_what_the_engine_told() {
        let path = std::env::temp_dir().join(format!("tether-told-{}", std::process::id()));
        std::fs::write(
            &path,
            "run w42\ndir /runs/a b\nstep 0\nstep 1\nstep x\nnoise\nstep 7\nste",
        )
        .unwrap();
        let told = Told::read(File::open(&path).unwrap());
        assert_eq!(told.run.as_deref(), Some("w42"));
        assert_eq!(told.dir, Some(PathBuf::from("/runs/a b")));
        assert_eq!(told.step, Some(7), "a bad or cut line changes nothing");
        std::fs::remove_file(&path).unwrap();
        assert_eq!(Told::read(File::open("/dev/null").unwrap()).step, None);
        // a folder's name need not be UTF-8, and a bad line does not stop the reading
        std::fs::write(&path, b"dir /runs/\xff\nstep \xfe\nstep 3\n").unwrap();
        let told = Told::read(File::open(&path).unwrap());
        use std::os::unix::ffi::OsStrExt;
        assert_eq!(
            told.dir.as_deref().map(|d| d.as_os_str().as_bytes()),
            Some(&b"/runs/\xff"[..])
        );
        assert_eq!(told.step, Some(3));
        std::fs::remove_file(&path).unwrap();
    }
}
