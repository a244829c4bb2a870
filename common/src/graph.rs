//! Graph metrics of the ground truth: the Laplacian of a graph over agents 1..N
//! ((3.9)-(3.10) for `G_n`, (3.8) for `G_s`), its Fiedler value and connectivity.

use nalgebra::DMatrix;

/// An undirected edge between two agents, as 0-based indices into the agent list.
pub type Edge = (usize, usize);

/// Laplacian `L = D - A` of the undirected graph with `n` vertices and `edges`
/// ((3.9)-(3.10): `l_ij = -1` for an edge, `l_ii` = degree). Duplicate edges count once.
pub fn laplacian(n: usize, edges: &[Edge]) -> DMatrix<f64> {
    let mut l = DMatrix::zeros(n, n);
    for &(i, j) in edges {
        if i != j && l[(i, j)] == 0.0 {
            l[(i, j)] = -1.0;
            l[(j, i)] = -1.0;
            l[(i, i)] += 1.0;
            l[(j, j)] += 1.0;
        }
    }
    l
}

/// The Fiedler value: the second-smallest eigenvalue of a Laplacian, positive exactly when
/// the graph is connected. 0 for fewer than two vertices.
pub fn fiedler_value(laplacian: &DMatrix<f64>) -> f64 {
    if laplacian.nrows() < 2 {
        return 0.0;
    }
    // the eigenvalues only: the same QR iterations as with the eigenvectors, bit for bit,
    // without accumulating them
    let mut ev: Vec<f64> = laplacian.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    // round-off can leave the zero eigenvalue of a disconnected graph at -1e-16
    ev[1].max(0.0)
}

/// Whether the graph with `n` vertices and `edges` is connected.
pub fn is_connected(n: usize, edges: &[Edge]) -> bool {
    components(&vec![true; n], edges).len() <= 1
}

/// The connected components of the graph on the vertices `i` with `present[i]` and the
/// `edges` between them (depth-first search; an edge to an absent vertex is ignored): each
/// component by increasing vertex, the components ordered by their lowest vertex.
pub fn components(present: &[bool], edges: &[Edge]) -> Vec<Vec<usize>> {
    let n = present.len();
    let mut adj = vec![Vec::new(); n];
    for &(i, j) in edges {
        adj[i].push(j);
        adj[j].push(i);
    }
    let mut seen = vec![false; n];
    let mut out = Vec::new();
    for start in (0..n).filter(|&i| present[i]) {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let (mut stack, mut part) = (vec![start], vec![]);
        while let Some(v) = stack.pop() {
            part.push(v);
            for &w in &adj[v] {
                if !seen[w] && present[w] {
                    seen[w] = true;
                    stack.push(w);
                }
            }
        }
        part.sort_unstable();
        out.push(part);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(n: usize) -> Vec<Edge> {
        (0..n - 1).map(|i| (i, i + 1)).collect()
    }

    #[test]
    fn fiedler_of_a_path_is_2_minus_2_cos_pi_over_n() {
        for n in [2, 3, 5, 8] {
            let l = laplacian(n, &path(n));
            let expect = 2.0 - 2.0 * (std::f64::consts::PI / n as f64).cos();
            assert!((fiedler_value(&l) - expect).abs() < 1e-12, "n={n}");
            assert!(is_connected(n, &path(n)));
        }
        // the five-agent chain of the thesis's runs: 0.382
        assert!((fiedler_value(&laplacian(5, &path(5))) - 0.381966).abs() < 1e-6);
    }

    #[test]
    fn fiedler_of_a_complete_graph_is_n() {
        let n = 6;
        let edges: Vec<Edge> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .collect();
        assert!((fiedler_value(&laplacian(n, &edges)) - n as f64).abs() < 1e-12);
    }

    #[test]
    fn disconnected_graph_has_zero_fiedler_value() {
        let edges = [(0, 1), (2, 3)];
        assert_eq!(fiedler_value(&laplacian(4, &edges)), 0.0);
        assert!(!is_connected(4, &edges));
        assert_eq!(fiedler_value(&laplacian(3, &[])), 0.0);
        assert!(!is_connected(3, &[]));
    }

    #[test]
    fn laplacian_rows_sum_to_zero_and_ignore_duplicates() {
        let l = laplacian(3, &[(0, 1), (1, 0), (1, 2)]);
        for i in 0..3 {
            assert_eq!(l.row(i).sum(), 0.0);
        }
        assert_eq!(l[(1, 1)], 2.0);
    }

    #[test]
    fn components_skip_absent_vertices_and_their_edges() {
        // 0-1-2 and 3-4; vertex 1 absent splits 0 from 2
        let edges = [(0, 1), (1, 2), (3, 4)];
        assert_eq!(
            components(&[true; 5], &edges),
            vec![vec![0, 1, 2], vec![3, 4]]
        );
        assert_eq!(
            components(&[true, false, true, true, true], &edges),
            vec![vec![0], vec![2], vec![3, 4]]
        );
        assert!(components(&[], &edges[..0]).is_empty());
        assert!(is_connected(0, &[]) && is_connected(1, &[]));
    }
}
