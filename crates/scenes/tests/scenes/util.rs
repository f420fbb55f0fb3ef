use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use timestep_scenes::{Scene, SceneError};

/// Counts the bytes each thread allocates, to show that huge scenes are refused before allocating.
pub struct CountingAllocator;

thread_local! {
    static ALLOCATED: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATED.try_with(|a| a.set(a.get().saturating_add(layout.size())));
        System.alloc(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Bytes allocated by this thread while running `f`, and its result.
pub fn allocated_by<T>(f: impl FnOnce() -> T) -> (usize, T) {
    let before = ALLOCATED.with(|a| a.get());
    let out = f();
    let after = ALLOCATED.with(|a| a.get());
    (after - before, out)
}

/// The label used for inline test files.
pub const FILE: &str = "test.toml";

/// Parse `text` as a scene file labelled [`FILE`].
pub fn parse(text: &str) -> Result<Scene, SceneError> {
    timestep_scenes::from_toml_str(text, FILE)
}

/// Parse `text`, which must fail, and return the error after checking its message names the file.
pub fn parse_err(text: &str) -> SceneError {
    match parse(text) {
        Ok(s) => panic!("expected an error, got scene {:?} from\n{text}", s.name),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains(FILE), "message does not name the file: {msg}");
            e
        }
    }
}

/// A valid two-particle scene with one spring; `{P1}` extra keys go into particle 1,
/// `{S}` into the spring, `{TOP}` at the top.
pub fn two_particles(top: &str, p1: &str, spring: &str) -> String {
    format!(
        "{top}\nt_end = 1.0\n\n[[particles]]\nposition = [0.0, 0.0, 0.0]\npinned = true\n\n\
         [[particles]]\nposition = [1.0, 0.0, 0.0]\n{p1}\n\n[[springs]]\nparticles = [0, 1]\n{spring}\n"
    )
}

/// Assert that two scenes have the same system, state, springs, forces and times.
pub fn assert_same(a: &Scene, b: &Scene) {
    assert_eq!(a.name, b.name);
    assert_eq!(
        a.system.particles(),
        b.system.particles(),
        "particles of {}",
        a.name
    );
    assert_eq!(a.initial, b.initial, "initial state of {}", a.name);
    assert_eq!(a.springs, b.springs, "springs of {}", a.name);
    assert_eq!(a.forces, b.forces, "forces of {}", a.name);
    assert_eq!(a.t_end, b.t_end, "t_end of {}", a.name);
    assert_eq!(a.dt, b.dt, "dt of {}", a.name);
    assert_eq!(a.known_answer, b.known_answer, "known answer of {}", a.name);
    assert_eq!(a.faces, b.faces, "faces of {}", a.name);
    let names = |s: &Scene| -> Vec<&'static str> {
        s.system.force_list().iter().map(|f| f.name()).collect()
    };
    assert_eq!(names(a), names(b));
    // The built systems agree, too: forces at a moved, moving state.
    let x: Vec<f64> = a
        .initial
        .x
        .iter()
        .enumerate()
        .map(|(i, x)| x + 0.01 * (i as f64).sin())
        .collect();
    let mut v: Vec<f64> = (0..x.len()).map(|i| 0.1 * (i as f64).cos()).collect();
    for p in a.system.particles().pinned() {
        v[3 * p..3 * p + 3].fill(0.0);
    }
    let (mut fa, mut fb) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    a.system.forces_at(&x, &v, 0.0, &mut fa);
    b.system.forces_at(&x, &v, 0.0, &mut fb);
    assert_eq!(fa, fb, "forces of {}", a.name);
}
