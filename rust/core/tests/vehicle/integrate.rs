//! Integrators against exact solutions and each other.

use rpms_core::nalgebra::DVector;
use rpms_core::{
    rk4_step, simulate, DiscreteMap, Error, HalfCar, Method, QuarterCar, Simulator, Stop, VehicleModel,
};

/// Free response from a displaced body: x(t) = expm(A t) x0.
fn free_response_error(method: Method, dt: f64, t_end: f64) -> f64 {
    let car = HalfCar::paper();
    let sys = car.linear_system().unwrap();
    let x0 = [0.0, 0.0, 0.02, 0.01, 0.0, 0.0, 0.0, 0.0];
    let steps = (t_end / dt).round() as usize;
    let map = DiscreteMap::new(&car, dt, method).unwrap();
    let inputs = vec![[0.0; 2]; steps + 1];
    let mut states = vec![[0.0; 8]; steps + 1];
    map.integrate(&x0, &inputs, &mut states, Stop::never()).unwrap();
    let exact = (&sys.a * (steps as f64 * dt)).exp() * DVector::from_column_slice(&x0);
    (0..8).map(|i| (states[steps][i] - exact[i]).abs()).fold(0.0, f64::max) / exact.amax()
}

#[test]
fn rk4_converges_with_order_four() {
    let hs = [0.02, 0.01, 0.005, 0.0025];
    let errs: Vec<f64> = hs.iter().map(|&h| free_response_error(Method::Rk4, h, 1.0)).collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 4.0).abs() < 0.2, "observed order {order}, errors {errs:?}");
    }
}

#[test]
fn exact_method_matches_matrix_exponential() {
    for dt in [0.004, 0.0006, 0.03] {
        let err = free_response_error(Method::Exact, dt, 1.2);
        assert!(err < 1e-11, "dt {dt}: {err}");
    }
}

#[test]
fn rk4_map_equals_direct_rk4_steps() {
    let car = HalfCar::paper();
    let dt = 0.0006;
    let map = DiscreteMap::new(&car, dt, Method::Rk4).unwrap();
    let road = |k: usize| [0.01 * (k as f64 * 0.05).sin(), 0.01 * (k as f64 * 0.05 - 2.0).sin()];
    let mut direct = car.static_state(&road(0)).unwrap();
    let mut mapped = direct;
    for k in 0..2000 {
        direct = rk4_step(&car, &direct, &road(k), &road(k + 1), dt);
        mapped = map.step(&mapped, &road(k), &road(k + 1));
    }
    for i in 0..8 {
        assert!((direct[i] - mapped[i]).abs() < 1e-13 * direct.iter().map(|v| v.abs()).fold(0.0, f64::max));
    }
}

/// For a piecewise-linear input both methods integrate the same input, so
/// their difference is RK4's truncation error alone.
#[test]
fn rk4_and_exact_agree_on_a_rough_input() {
    let car = HalfCar::paper();
    let dt = 0.01 / (60.0 / 3.6);
    // A deterministic rough input: a sum of incommensurate sines.
    let inputs: Vec<[f64; 2]> = (0..2500)
        .map(|k| {
            let s = k as f64 * 0.01;
            let z = |s: f64| 0.01 * (s * 1.3).sin() + 0.003 * (s * 7.7).sin() + 0.0005 * (s * 41.0).sin();
            [z(s + 2.36), z(s)]
        })
        .collect();
    let a = simulate(&car, &inputs, dt, Method::Rk4).unwrap();
    let b = simulate(&car, &inputs, dt, Method::Exact).unwrap();
    for i in 0..8 {
        let rms = (b.states.iter().map(|x| x[i] * x[i]).sum::<f64>() / b.states.len() as f64).sqrt();
        let err = a.states.iter().zip(&b.states).map(|(p, q)| (p[i] - q[i]).abs()).fold(0.0, f64::max);
        assert!(err < 1e-6 * rms, "state {i}: {err} vs rms {rms}");
    }
}

#[test]
fn flat_road_gives_exactly_zero_motion() {
    for method in [Method::Rk4, Method::Exact] {
        let r = simulate(&HalfCar::paper(), &vec![[0.0; 2]; 3000], 0.0006, method).unwrap();
        assert!(r.states.iter().flatten().all(|&v| v == 0.0));
        assert!(r.accelerations.iter().all(|&v| v == 0.0));
        let loads = HalfCar::paper().static_tyre_loads();
        assert!(r.tyre_forces.iter().all(|f| *f == loads));
    }
}

#[test]
fn raised_flat_road_keeps_the_car_at_rest() {
    let car = HalfCar::paper();
    let r = simulate(&car, &vec![[0.1; 2]; 3000], 0.0006, Method::Rk4).unwrap();
    for x in &r.states {
        for p in &x[..3] {
            assert!((p - 0.1).abs() < 1e-14);
        }
        // Round-off only: Phi - I and G0 + G1 cancel to about 1e-13 of 0.1 m.
        for v in &x[3..] {
            assert!(v.abs() < 1e-12, "{x:?}");
        }
    }
}

#[test]
fn front_step_settles_to_the_static_state() {
    // A quarter car driven slowly onto a 30 mm step: the final position is
    // the step height with the suspension back at its static length.
    let q = QuarterCar::paper_front();
    let dt = 0.001;
    let inputs: Vec<[f64; 1]> = (0..20_000).map(|k| [if k < 100 { 0.0 } else { 0.03 }]).collect();
    let r = simulate(&q, &inputs, dt, Method::Exact).unwrap();
    let last = r.states.last().unwrap();
    assert!((last[0] - 0.03).abs() < 1e-9 && (last[1] - 0.03).abs() < 1e-9, "{last:?}");
    assert!(r.suspension_deflections.last().unwrap()[0].abs() < 1e-9);
    // The static tyre load is back too: (ms + mu) g.
    let load = (q.ms + q.mu) * rpms_core::GRAVITY;
    assert!((r.tyre_forces.last().unwrap()[0] - load).abs() < 1e-5);
}

#[test]
fn unstable_rk4_step_is_refused_with_the_limit() {
    let car = HalfCar::paper();
    let err = match DiscreteMap::new(&car, 0.2, Method::Rk4) {
        Err(e) => e,
        Ok(_) => panic!("0.2 s must be unstable"),
    };
    let Error::UnstableStep { max_stable_dt, h_lambda_max, .. } = err.clone() else { panic!("{err:?}") };
    assert!(h_lambda_max > 2.5);
    assert!(err.to_string().starts_with("dt:"));
    // Just inside the limit the map is stable, just outside it is refused.
    let inside = DiscreteMap::new(&car, max_stable_dt * 0.999, Method::Rk4).unwrap();
    assert!(inside.spectral_radius() <= 1.0);
    assert!(DiscreteMap::new(&car, max_stable_dt * 1.001, Method::Rk4).is_err());
    // The exact method has no limit.
    let exact = DiscreteMap::new(&car, 0.2, Method::Exact).unwrap();
    assert!(exact.spectral_radius() < 1.0);
}

#[test]
fn bad_run_inputs_are_named() {
    let car = HalfCar::paper();
    let mut inputs = vec![[0.0; 2]; 10];
    inputs[4][1] = f64::NAN;
    let err = simulate(&car, &inputs, 0.001, Method::Rk4).unwrap_err();
    assert!(err.to_string().starts_with("road:"), "{err}");
    assert!(simulate(&car, &inputs[..1], 0.001, Method::Rk4).unwrap_err().to_string().starts_with("road:"));
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = simulate(&car, &[[0.0; 2]; 10], dt, Method::Exact).unwrap_err();
        assert!(err.to_string().starts_with("dt:"), "{err}");
    }
    assert!("euler".parse::<Method>().unwrap_err().to_string().starts_with("method:"));
}

#[test]
fn run_into_reuses_buffers_and_matches_run() {
    let car = HalfCar::paper();
    let sim = Simulator::new(&car, 0.0006, Method::Rk4).unwrap();
    let inputs: Vec<[f64; 2]> = (0..500).map(|k| [(k as f64 * 0.01).sin() * 0.01, 0.0]).collect();
    let mut out = sim.run(&inputs).unwrap();
    let first = out.clone();
    sim.run_into(&inputs, &mut out, Stop::never()).unwrap();
    assert_eq!(out, first);
    assert_eq!(out.accelerations.len(), 500 * 4);
    // Accelerations are the rate of the rate states.
    let sys = car.linear_system().unwrap();
    let k = 250;
    let x = DVector::from_column_slice(&out.states[k]);
    let y = DVector::from_column_slice(&inputs[k]);
    let yd = DVector::from_column_slice(&out.road_rates[k]);
    let want: DVector<f64> = &sys.a * x + &sys.b * y + &sys.e * yd;
    for i in 0..4 {
        assert!((out.accelerations[k * 4 + i] - want[4 + i]).abs() < 1e-12);
    }
}

#[test]
fn substeps_cut_rk4_error_by_the_fourth_power() {
    // 10 km/h at 1 cm: dt = 3.6 ms, where one RK4 step is visibly inexact.
    let car = HalfCar::paper();
    let dt = 0.0036;
    let inputs: Vec<[f64; 2]> = (0..3000)
        .map(|k| {
            let z = |s: f64| 0.01 * (s * 1.3).sin() + 0.003 * (s * 7.7).sin() + 0.0005 * (s * 41.0).sin();
            let s = k as f64 * 0.01;
            [z(s + 2.36), z(s)]
        })
        .collect();
    let exact = Simulator::new(&car, dt, Method::Exact).unwrap().run(&inputs).unwrap();
    let err = |n: usize| {
        let r = Simulator::with_substeps(&car, dt, Method::Rk4, n).unwrap().run(&inputs).unwrap();
        r.states.iter().zip(&exact.states).map(|(p, q)| (p[4] - q[4]).abs()).fold(0.0, f64::max)
    };
    let (e1, e2, e4) = (err(1), err(2), err(4));
    assert!(((e1 / e2).log2() - 4.0).abs() < 0.25, "{e1} {e2}");
    assert!(((e2 / e4).log2() - 4.0).abs() < 0.25, "{e2} {e4}");
    assert!(DiscreteMap::with_substeps(&car, dt, Method::Exact, 2).is_err());
    assert!(DiscreteMap::with_substeps(&car, dt, Method::Rk4, 0).is_err());
    // An unstable step becomes stable when split.
    assert!(DiscreteMap::new(&car, 0.08, Method::Rk4).is_err());
    assert!(DiscreteMap::with_substeps(&car, 0.08, Method::Rk4, 2).is_ok());
}
