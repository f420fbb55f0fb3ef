//! The greedy colouring: its invariants on a cloth grid and on random graphs.
use proptest::prelude::*;
use timestep_kernels::Colouring;

/// Springs of an `n x n` grid: structural, shear and bend, in a generator's row order.
fn grid(n: u32) -> (Vec<u32>, Vec<u32>) {
    let (mut i, mut j) = (Vec::new(), Vec::new());
    let at = |r: u32, c: u32| r * n + c;
    for r in 0..n {
        for c in 0..n {
            for (dr, dc) in [(0, 1), (1, 0), (1, 1), (0, 2), (2, 0)] {
                if r + dr < n && c + dc < n {
                    i.push(at(r, c));
                    j.push(at(r + dr, c + dc));
                }
            }
            if r + 1 < n && c >= 1 {
                i.push(at(r, c));
                j.push(at(r + 1, c - 1));
            }
        }
    }
    (i, j)
}

fn shares(i: &[u32], j: &[u32], s: usize, t: usize) -> bool {
    i[s] == i[t] || i[s] == j[t] || j[s] == i[t] || j[s] == j[t]
}

/// No two constraints of one colour share a particle.
fn check_independent(i: &[u32], j: &[u32], colouring: &Colouring) -> Result<(), String> {
    for c in 0..colouring.colours() {
        let members = &colouring.order[colouring.range(c)];
        let mut seen = std::collections::HashSet::new();
        for &s in members {
            let s = s as usize;
            if !seen.insert(i[s]) || (j[s] != i[s] && !seen.insert(j[s])) {
                return Err(format!("colour {c}: constraint {s} shares a particle"));
            }
        }
    }
    Ok(())
}

/// Each constraint has the lowest colour it could take: every lower colour is held by an
/// earlier constraint sharing one of its particles.
fn check_lowest(i: &[u32], j: &[u32], colouring: &Colouring) -> Result<(), String> {
    for s in 0..i.len() {
        for lower in 0..colouring.colour[s] {
            let blocked = (0..s).any(|t| colouring.colour[t] == lower && shares(i, j, s, t));
            if !blocked {
                return Err(format!(
                    "constraint {s} has colour {} but could take {lower}",
                    colouring.colour[s]
                ));
            }
        }
    }
    Ok(())
}

/// The order lists colour 0, 1, ..., each colour in input order, every constraint once.
fn check_order(colouring: &Colouring) -> Result<(), String> {
    let n = colouring.colour.len();
    if colouring.order.len() != n || colouring.starts.last().copied().unwrap_or(0) != n {
        return Err("order and starts do not cover every constraint".into());
    }
    for c in 0..colouring.colours() {
        let members = &colouring.order[colouring.range(c)];
        if !members.windows(2).all(|w| w[0] < w[1]) {
            return Err(format!("colour {c} is not in input order"));
        }
        if members
            .iter()
            .any(|&s| colouring.colour[s as usize] as usize != c)
        {
            return Err(format!("colour {c} holds another colour's constraint"));
        }
    }
    Ok(())
}

#[test]
fn a_grids_colouring_is_independent_lowest_and_ordered() {
    let (i, j) = grid(12);
    let colouring = Colouring::greedy(&i, &j);
    check_independent(&i, &j, &colouring).unwrap();
    check_lowest(&i, &j, &colouring).unwrap();
    check_order(&colouring).unwrap();
    // Each particle has at most 12 constraints: a greedy colouring needs at most 23 colours.
    assert!(colouring.colours() <= 23, "{} colours", colouring.colours());
}

#[test]
fn a_colouring_that_skips_a_colour_is_caught() {
    let (i, j) = (vec![0, 2], vec![1, 3]);
    let mut colouring = Colouring::greedy(&i, &j);
    assert_eq!(colouring.colour, vec![0, 0]);
    colouring.colour[1] = 1;
    assert!(check_lowest(&i, &j, &colouring).is_err());
}

#[test]
fn a_path_alternates_two_colours() {
    // 0-1, 1-2, 2-3, 3-4: colours 0, 1, 0, 1; order 0, 2, 1, 3.
    let colouring = Colouring::greedy(&[0, 1, 2, 3], &[1, 2, 3, 4]);
    assert_eq!(colouring.colour, vec![0, 1, 0, 1]);
    assert_eq!(colouring.order, vec![0, 2, 1, 3]);
    assert_eq!(colouring.starts, vec![0, 2, 4]);
}

#[test]
fn a_star_of_seventy_needs_seventy_colours() {
    // Every constraint shares particle 0: past one 64-bit word of colours.
    let i = vec![0u32; 70];
    let j: Vec<u32> = (1..=70).collect();
    let colouring = Colouring::greedy(&i, &j);
    assert_eq!(colouring.colour, (0..70).collect::<Vec<u32>>());
    check_lowest(&i, &j, &colouring).unwrap();
}

/// `by_particle`: the same colours, each colour's members the same set, visited by lower
/// particle index (ties in input order).
fn check_by_particle(i: &[u32], j: &[u32], greedy: &Colouring) -> Result<(), String> {
    let sorted = greedy.by_particle(i, j);
    if (&sorted.colour, &sorted.starts) != (&greedy.colour, &greedy.starts) {
        return Err("by_particle changed the colours".into());
    }
    let low = |s: u32| i[s as usize].min(j[s as usize]);
    for c in 0..greedy.colours() {
        let (mut a, b) = (
            sorted.order[sorted.range(c)].to_vec(),
            &greedy.order[greedy.range(c)],
        );
        if !a.windows(2).all(|w| (low(w[0]), w[0]) < (low(w[1]), w[1])) {
            return Err(format!(
                "colour {c} is not by lower particle, then input order"
            ));
        }
        a.sort_unstable();
        if a != b {
            return Err(format!("colour {c} holds other constraints"));
        }
    }
    Ok(())
}

#[test]
fn a_grids_colours_by_particle_keep_their_members() {
    // The grid's springs last to first: each colour's input order runs against the
    // particles' order, so the sort moves them.
    let (mut i, mut j) = grid(12);
    i.reverse();
    j.reverse();
    let greedy = Colouring::greedy(&i, &j);
    check_by_particle(&i, &j, &greedy).unwrap();
    assert_ne!(greedy.by_particle(&i, &j).order, greedy.order);
}

proptest! {
    #[test]
    fn random_graphs_colour_by_particle(
        edges in proptest::collection::vec((0u32..40, 0u32..40), 0..300)
    ) {
        let i: Vec<u32> = edges.iter().map(|e| e.0).collect();
        let j: Vec<u32> = edges.iter().map(|e| e.1).collect();
        prop_assert_eq!(check_by_particle(&i, &j, &Colouring::greedy(&i, &j)), Ok(()));
    }

    #[test]
    fn random_graphs_colour_independently_and_lowest(
        edges in proptest::collection::vec((0u32..40, 0u32..40), 0..300)
    ) {
        let i: Vec<u32> = edges.iter().map(|e| e.0).collect();
        let j: Vec<u32> = edges.iter().map(|e| e.1).collect();
        let colouring = Colouring::greedy(&i, &j);
        prop_assert_eq!(check_independent(&i, &j, &colouring), Ok(()));
        prop_assert_eq!(check_lowest(&i, &j, &colouring), Ok(()));
        prop_assert_eq!(check_order(&colouring), Ok(()));
    }
}
