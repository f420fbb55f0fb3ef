//! A constant wind on one free particle: x(t) = x0 + v0 t + F t^2 / (2 m) exactly, which
//! methods exact on constant forces (RK4, velocity Verlet, implicit midpoint) reproduce.
use downstream_wind::Wind;
use timestep_integrators::by_name;
use timestep_model::{check_force_jacobian, Particles, Snapshot, State, System};

#[test]
fn constant_wind_gives_the_parabola_exactly() {
    let (push, m) = (0.6, 2.0);
    let wind = Wind {
        push,
        speed: 0.0,
        drag: 0.0,
        turn_rate: 0.0,
    }; // F = (0.6, 0, 0) N
    let mut system = System::new(Particles::new(vec![m], &[]).unwrap());
    system.add_force(wind).unwrap();
    let (x0, v0) = ([1.0, 2.0, 3.0], [0.5, -1.0, 0.25]);
    for method in ["rk4", "velocity-verlet", "implicit-midpoint"] {
        let mut state = State::new(x0.to_vec(), v0.to_vec()).unwrap();
        let mut stepper = by_name(method).unwrap().init(&system).unwrap();
        for _ in 0..40 {
            stepper.step(&system, &mut state, 0.05).unwrap();
        }
        let t = state.t;
        for k in 0..3 {
            let f = if k == 0 { push } else { 0.0 };
            let exact = x0[k] + v0[k] * t + f * t * t / (2.0 * m);
            assert!(
                (state.x[k] - exact).abs() < 1e-12,
                "{method}: x[{k}] = {} vs {exact}",
                state.x[k]
            );
        }
    }
}

#[test]
fn the_wind_jacobian_matches_finite_differences() {
    let wind = Wind {
        push: 0.2,
        speed: 3.0,
        drag: 0.05,
        turn_rate: 0.5,
    };
    let (x, v, mass) = (
        [0.0; 6],
        [0.2, -0.1, 0.4, 1.0, 0.0, -0.3],
        [0.5, f64::INFINITY],
    );
    let check = check_force_jacobian(
        &wind,
        &Snapshot {
            x: &x,
            v: &v,
            t: 1.3,
            mass: &mass,
        },
        1e-6,
    );
    assert!(check.max_error() < 1e-8, "{check:?}");
}
