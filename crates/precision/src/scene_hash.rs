//! A hash of a scene's content (not its name), so an edited scene never reuses a cached reference.
use timestep_model::DampedPair;
use timestep_scenes::{ForceSpec, Scene};

/// FNV-1a, 64 bit (Fowler-Noll-Vo): small, stable across platforms and Rust versions.
struct Fnv1a(u64);

impl Fnv1a {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn dampers(&mut self, d: &[DampedPair]) {
        self.bytes(b"spring-damping");
        self.u64(d.len() as u64);
        for p in d {
            self.u64(p.i as u64);
            self.u64(p.j as u64);
            self.f64(p.c);
        }
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
}

/// Hex digest (16 digits) of everything that shapes a run of `scene`: masses, pinned
/// particles, initial positions, velocities and time, springs and forces in order. The name,
/// default dt and `t_end` are left out (a reference is keyed by `t_end` separately).
pub fn scene_hash(scene: &Scene) -> String {
    let mut h = Fnv1a::new();
    let particles = scene.system.particles();
    h.f64s(particles.masses());
    for i in 0..particles.len() {
        h.bytes(&[u8::from(particles.is_pinned(i))]);
    }
    h.f64s(&scene.initial.x);
    h.f64s(&scene.initial.v);
    h.f64(scene.initial.t);
    h.u64(scene.springs.len() as u64);
    for s in &scene.springs {
        h.u64(s.i as u64);
        h.u64(s.j as u64);
        h.f64(s.k);
        h.f64(s.rest_length);
    }
    for f in &scene.forces {
        match f {
            ForceSpec::Springs => h.bytes(b"springs"),
            ForceSpec::SpringDamping(d) => h.dampers(d),
            // The same physics as springs then their dampers: the same hash.
            ForceSpec::DampedSprings(d) => {
                h.bytes(b"springs");
                h.dampers(d);
            }
            ForceSpec::Drag { c } => {
                h.bytes(b"drag");
                h.f64(*c);
            }
            ForceSpec::Gravity { g } => {
                h.bytes(b"gravity");
                h.f64s(g);
            }
        }
    }
    format!("{:016x}", h.0)
}

/// Hex digest (16 digits, FNV-1a) of `bytes`: the same hash as [`scene_hash`], for other
/// cache keys (e.g. the source text of the code that made a cached result).
pub fn content_hash(bytes: &[u8]) -> String {
    let mut h = Fnv1a::new();
    h.bytes(bytes);
    format!("{:016x}", h.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use timestep_scenes::{builtin, from_toml_str};

    #[test]
    fn the_hash_follows_content_not_name() {
        let a = builtin("chain-4").unwrap();
        let b = builtin("chain-4").unwrap();
        assert_eq!(scene_hash(&a), scene_hash(&b));
        assert_ne!(scene_hash(&a), scene_hash(&builtin("chain-5").unwrap()));
        let mut moved = a.try_clone().unwrap();
        moved.initial.x[4] += 1e-12;
        assert_ne!(scene_hash(&a), scene_hash(&moved));
        let mut renamed = a.try_clone().unwrap();
        renamed.name = "another".into();
        assert_eq!(scene_hash(&a), scene_hash(&renamed));
    }

    #[test]
    fn content_hash_is_fnv1a_64() {
        // The published FNV-1a 64-bit test vectors.
        assert_eq!(content_hash(b""), "cbf29ce484222325");
        assert_eq!(content_hash(b"a"), "af63dc4c8601ec8c");
        assert_eq!(content_hash(b"foobar"), "85944171f73967e8");
    }

    #[test]
    fn an_edited_scene_file_hashes_differently() {
        let text = |k: f64| {
            format!(
                "t_end = 1.0\n[[particles]]\nposition = [0.0, 0.0, 0.0]\npinned = true\n\
                 [[particles]]\nposition = [1.0, 0.0, 0.0]\nmass = 1.0\n\
                 [[springs]]\nparticles = [0, 1]\nk = {k}\n"
            )
        };
        let (a, b) = (
            from_toml_str(&text(10.0), "a.toml"),
            from_toml_str(&text(11.0), "b.toml"),
        );
        match (a, b) {
            (Ok(a), Ok(b)) => assert_ne!(scene_hash(&a), scene_hash(&b)),
            (a, b) => panic!("scene files did not parse: {:?} {:?}", a.err(), b.err()),
        }
    }
}
