//! Clarabel's compressed-column matrices of a subproblem, built in one counting pass: the
//! matrices `CscMatrix::new_from_triplets` gives for the same entries (by column, then by
//! row; a repeated `(row, column)` summed in the order added; explicit zeros kept), without
//! its sort of the triplets.

use clarabel::algebra::CscMatrix;

/// The `m x n` matrix whose row `r` holds the `(column, value)` entries of the `r`-th item
/// of `rows`.
pub fn from_rows<'a, R>(m: usize, n: usize, rows: R) -> CscMatrix<f64>
where
    R: Iterator<Item = &'a [(usize, f64)]> + Clone,
{
    // entries per column, then where each column starts
    let mut colptr = vec![0; n + 1];
    for &(c, _) in rows.clone().flatten() {
        colptr[c + 1] += 1;
    }
    for j in 0..n {
        colptr[j + 1] += colptr[j];
    }
    // each entry into its column, rows in order (a counting sort, stable)
    let mut next = colptr.clone();
    let mut rowval = vec![0; colptr[n]];
    let mut nzval = vec![0.0; colptr[n]];
    for (r, row) in rows.enumerate() {
        for &(c, v) in row {
            rowval[next[c]] = r;
            nzval[next[c]] = v;
            next[c] += 1;
        }
    }
    // a row repeated within a column is summed into its first entry, left to right
    let mut write = 0;
    for j in 0..n {
        let (start, end) = (colptr[j], colptr[j + 1]);
        colptr[j] = write;
        for read in start..end {
            if read > start && rowval[read] == rowval[read - 1] {
                nzval[write - 1] += nzval[read];
            } else {
                rowval[write] = rowval[read];
                nzval[write] = nzval[read];
                write += 1;
            }
        }
    }
    colptr[n] = write;
    rowval.truncate(write);
    nzval.truncate(write);
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tether_tests::Rng;

    /// The same matrix as `new_from_triplets`, bit for bit, over random rows with repeated
    /// entries (two and three of a kind), explicit zeros, empty rows and empty columns.
    #[test]
    fn from_rows_is_new_from_triplets() {
        let mut rng = Rng::seeded(0x00c5_c0de);
        for _ in 0..500 {
            let (m, n) = (rng.below(12), 1 + rng.below(8));
            let rows: Vec<Vec<(usize, f64)>> = (0..m)
                .map(|_| {
                    let len = rng.below(5);
                    let mut row: Vec<(usize, f64)> = (0..len)
                        .map(|_| (rng.below(n), rng.uniform(-1.0, 1.0)))
                        .collect();
                    if len > 0 && rng.below(4) == 0 {
                        row.push((row[0].0, 0.0));
                    }
                    row
                })
                .collect();
            let (mut i, mut j, mut v) = (Vec::new(), Vec::new(), Vec::new());
            for (r, row) in rows.iter().enumerate() {
                for &(c, x) in row {
                    i.push(r);
                    j.push(c);
                    v.push(x);
                }
            }
            let want = CscMatrix::new_from_triplets(m, n, i, j, v);
            let got = from_rows(m, n, rows.iter().map(Vec::as_slice));
            let bits = |a: &CscMatrix<f64>| {
                let values: Vec<u64> = a.nzval.iter().map(|x| x.to_bits()).collect();
                (a.m, a.n, a.colptr.clone(), a.rowval.clone(), values)
            };
            assert_eq!(bits(&got), bits(&want), "{rows:?}");
        }
    }
}
