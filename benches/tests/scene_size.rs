//! Scene sizes printed in docs/benchmarks.md come from the scene and match the counts
//! docs/scenes.md gives for cloth-N: 2N(N-1) structural + 2(N-1)^2 shear + 2N(N-2) bend
//! springs, 3 (N^2 - 2) free unknowns (two pinned corners).
use proptest::prelude::*;
use timestep_benches::scene_size::{grouped, SceneSize};

#[test]
fn cloth_16_has_1378_springs_and_762_free_unknowns() {
    let size = SceneSize::of(&timestep_benches::scene("cloth-16"));
    assert_eq!(
        size,
        SceneSize {
            particles: 256,
            springs: 1378,
            free_unknowns: 762
        }
    );
    assert_eq!(
        size.markdown_row("cloth-16"),
        "| cloth-16 | 256 | 1,378 | 762 |"
    );
}

#[test]
fn cloth_n_matches_the_scene_formulas() {
    for n in [3usize, 4, 8, 32, 64] {
        let size = SceneSize::of(&timestep_benches::scene(&format!("cloth-{n}")));
        let springs = 2 * n * (n - 1) + 2 * (n - 1) * (n - 1) + 2 * n * (n - 2);
        assert_eq!(size.springs, springs, "cloth-{n}");
        assert_eq!(size.particles, n * n, "cloth-{n}");
        assert_eq!(size.free_unknowns, 3 * (n * n - 2), "cloth-{n}");
    }
    let chain = SceneSize::of(&timestep_benches::scene("chain-64"));
    assert_eq!(
        (chain.particles, chain.springs, chain.free_unknowns),
        (64, 63, 189)
    );
}

proptest! {
    #[test]
    fn grouped_reads_back_as_the_number(n in 0usize..10_000_000_000) {
        let s = grouped(n);
        prop_assert_eq!(s.replace(',', "").parse::<usize>().unwrap(), n);
        prop_assert!(s.split(',').skip(1).all(|g| g.len() == 3));
        prop_assert!(s.split(',').next().is_some_and(|g| (1..=3).contains(&g.len())));
    }
}
