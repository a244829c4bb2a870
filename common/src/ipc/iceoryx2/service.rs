//! tether's iceoryx2 service type, [`Ipc`]: every building block of `ipc::Service`
//! (POSIX shared memory, unix-datagram events, the same storages and allocators), with one
//! difference, how node ids are made.
//!
//! `ipc::Service` makes every node's id from a counter in a system-wide shared-memory
//! segment (`<prefix>…node.0_10_0.global_mgmt`), which iceoryx2 0.10 creates and then sets
//! to mode 0666 whatever the umask (`GlobalManagementSegment::open_or_create` asks for
//! global access). Between its creation and any later `chmod`, a process of another user
//! can open it for writing and keep the handle (it did in 14 of 16 starts), and writing into
//! it made runs fail to start. [`ProcessIds`] makes node ids the way iceoryx2 makes every
//! other id: the process id, the time and a counter of this process
//! (`UniqueSystemId::new`), unique among the processes of one host. No `global_mgmt`
//! segment is ever made, so there is no window to close (see `docs/decisions.md`).
//!
//! Every process of a run (world, agents, the Python package) uses this type: a service
//! is the same whatever generator made the ids of the nodes that opened it.

use core::fmt::Debug;
use iceoryx2::config::Config;
use iceoryx2::service::Service;
use iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
use iceoryx2::unique_id_generator::{
    Entity, UniqueId, UniqueIdGenerator, UniqueIdGeneratorDetailsError,
    UniqueIdGeneratorGenerateError,
};
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;

/// The iceoryx2 service type of every tether process: `ipc::Service` with node ids from
/// [`ProcessIds`].
#[derive(Debug, Clone)]
pub struct Ipc {}

impl Service for Ipc {
    type StaticStorage = static_storage::recommended::Ipc;
    type ConfigSerializer = serialize::recommended::Recommended;
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::PersistentIpc<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<T>;
    type ServiceNameHasher = hash::recommended::Recommended;
    type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
    type Connection = zero_copy_connection::recommended::Ipc;
    type Event = event::recommended::Ipc;
    type Monitoring = monitoring::recommended::Ipc;
    type Reactor = reactor::recommended::Ipc;
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> =
        arc_sync_policy::single_threaded::SingleThreaded<T>;
    type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<KeyType>;
    type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
    type UniqueId = ProcessIds;
}

impl iceoryx2::service::internal::ServiceInternal<Ipc> for Ipc {}

/// Ids unique on the host without any shared state: the process id, the time and a
/// counter of this process, as iceoryx2 makes the ids of everything but nodes.
#[derive(Debug)]
pub struct ProcessIds;

impl UniqueIdGenerator for ProcessIds {
    fn generate<S: Service>(
        _entity: Entity,
        _config: &Config,
    ) -> Result<UniqueId, UniqueIdGeneratorGenerateError> {
        let id =
            UniqueSystemId::new().map_err(|_| UniqueIdGeneratorGenerateError::GenerationError)?;
        // SAFETY: a `UniqueSystemId` is unique on the host, which is what a raw id must be.
        Ok(unsafe { UniqueId::from_raw_id(id.value()) })
    }

    fn pid(
        id: UniqueId,
    ) -> Result<iceoryx2_bb_posix::process::ProcessId, UniqueIdGeneratorDetailsError> {
        Ok(UniqueSystemId::from(id.value()).pid())
    }

    fn creation_time(
        id: UniqueId,
    ) -> Result<iceoryx2_bb_posix::clock::Time, UniqueIdGeneratorDetailsError> {
        Ok(UniqueSystemId::from(id.value()).creation_time())
    }
}
