//! The 7-DOF full car against its assembled matrices, the half car, and
//! its nonlinear effects.

use rpms_core::{simulate_stepped, FullCar, HalfCar, Method, Nonlinear, Simulator, Stop, VehicleModel};

fn road(s: f64) -> f64 {
    0.01 * (1.3 * s).sin() + 0.004 * (4.7 * s + 0.3).sin() + 0.001 * (23.0 * s).cos()
}

/// The force-balance derivative equals `A x + B y + E y'` from the matrices
/// assembled element by element.
#[test]
fn derivative_equals_the_assembled_matrices() {
    let mut car = FullCar::paper();
    car.arb_front = 9000.0;
    car.arb_rear = 4000.0;
    car.track_rear = 1.5;
    let sys = car.linear_system().unwrap();
    for k in 0..5 {
        let x: [f64; 14] = std::array::from_fn(|i| ((i * 7 + k * 3) as f64 * 0.37).sin() * 0.01);
        let y: [f64; 4] = std::array::from_fn(|i| ((i + k) as f64 * 1.1).cos() * 0.02);
        let yd: [f64; 4] = std::array::from_fn(|i| ((i * 2 + k) as f64 * 0.7).sin() * 0.3);
        let d = car.derivative(&x, &y, &yd);
        let m = &sys.a * nalgebra::DVector::from_column_slice(&x)
            + &sys.b * nalgebra::DVector::from_column_slice(&y)
            + &sys.e * nalgebra::DVector::from_column_slice(&yd);
        for i in 0..14 {
            assert!((d[i] - m[i]).abs() <= 1e-9 * (1.0 + m[i].abs()), "row {i}: {} vs {}", d[i], m[i]);
        }
    }
    // K and C are symmetric (springs and dampers store and dissipate energy).
    let so = car.second_order();
    assert!((&so.k - so.k.transpose()).amax() < 1e-9 && (&so.c - so.c.transpose()).amax() < 1e-9);
}

/// On equal left and right tracks the full car bounces and pitches as the
/// half car with each axle's two wheels lumped, and does not roll.
#[test]
fn equal_tracks_reproduce_the_half_car() {
    let (full, half) = (FullCar::paper(), HalfCar::paper());
    let dt = 0.01 / (60.0 / 3.6);
    let l = full.wheelbase();
    let n = 3000;
    let in4: Vec<[f64; 4]> = (0..n).map(|k| {
        let s = 5.0 + k as f64 * 0.01;
        [road(s), road(s), road(s - l), road(s - l)]
    }).collect();
    let in2: Vec<[f64; 2]> = in4.iter().map(|r| [r[0], r[2]]).collect();
    for method in [Method::Exact, Method::Rk4] {
        let rf = Simulator::new(&full, dt, method).unwrap().run(&in4).unwrap();
        let rh = Simulator::new(&half, dt, method).unwrap().run(&in2).unwrap();
        let scale = |j: usize| rh.states.iter().map(|x| x[j].abs()).fold(0.0, f64::max);
        for (xf, xh) in rf.states.iter().zip(&rh.states) {
            // (full index, half index): bounce, pitch, front and rear wheels, and rates.
            for (i, j) in [(0, 2), (1, 3), (3, 0), (4, 0), (5, 1), (6, 1), (7, 6), (8, 7), (10, 4), (12, 5)] {
                assert!((xf[i] - xh[j]).abs() <= 1e-6 * scale(j), "{method:?} state {i}: {} vs {}", xf[i], xh[j]);
            }
            assert!(xf[2].abs() < 1e-12 && xf[9].abs() < 1e-12, "rolled: {}", xf[2]);
        }
        let tf: f64 = rf.tyre_forces[100].iter().sum();
        let th: f64 = rh.tyre_forces[100].iter().sum();
        assert!((tf - th).abs() < 1e-6 * th);
    }
}

/// Modes: four body-and-axle pairs of the half car plus roll and the
/// wheel-hop modes of the antisymmetric motion.
#[test]
fn modes_include_the_half_cars() {
    let full = rpms_core::modes(&FullCar::paper().linear_system().unwrap().a);
    let half = rpms_core::modes(&HalfCar::paper().linear_system().unwrap().a);
    assert_eq!(full.len(), 7);
    for h in &half {
        assert!(full.iter().any(|f| (f.natural_hz - h.natural_hz).abs() < 1e-9 * h.natural_hz), "{h:?} not in {full:?}");
    }
}

fn bump_run(lift_off: bool, height: f64) -> rpms_core::Response<14, 4> {
    let mut car = FullCar::paper();
    car.nonlinear = Nonlinear { lift_off, ..Nonlinear::default() };
    let v = 80.0 / 3.6;
    let n = 1500;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * 0.01 / v).collect();
    let bump = |s: f64| if (5.0..5.3).contains(&s) { height * (std::f64::consts::PI * (s - 5.0) / 0.3).sin() } else { 0.0 };
    let l = car.wheelbase();
    let inputs: Vec<[f64; 4]> = (0..n).map(|k| {
        let s = k as f64 * 0.01;
        [bump(s), 0.0, bump(s - l), 0.0]
    }).collect();
    simulate_stepped(&car, &inputs, &time, None, 4, Stop::never()).unwrap()
}

#[test]
fn a_large_bump_lifts_the_wheel_off_and_the_tyre_never_pulls() {
    let on = bump_run(true, 0.08);
    let off = bump_run(false, 0.08);
    let lifted = on.tyre_forces.iter().filter(|f| f[0] == 0.0).count();
    assert!(lifted > 5, "the front left wheel never left the road");
    assert!(on.tyre_forces.iter().all(|f| f.iter().all(|v| *v >= 0.0)));
    assert!(off.tyre_forces.iter().any(|f| f[0] < 0.0), "the linear tyre should pull here");
    // Lift-off changes nothing (beyond round-off) before the wheel first
    // leaves the road.
    let first = on.tyre_forces.iter().position(|f| f[0] == 0.0).unwrap();
    let worst = on.states[..first].iter().zip(&off.states[..first])
        .flat_map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst}");
    let after = (on.states[first + 50][3] - off.states[first + 50][3]).abs();
    assert!(after > 1e-4, "the wheel's flight should change its motion: {after}");
}

#[test]
fn lift_off_switched_on_but_not_reached_leaves_the_linear_model() {
    let on = bump_run(true, 0.005);
    let car = FullCar::paper();
    assert!(on.tyre_forces.iter().all(|f| f.iter().all(|v| *v > 0.0)));
    let v = 80.0 / 3.6;
    let map = Simulator::with_substeps(&car, 0.01 / v, Method::Rk4, 4).unwrap();
    let inputs: Vec<[f64; 4]> = (0..1500).map(|k| {
        let s = k as f64 * 0.01;
        let bump = |s: f64| if (5.0..5.3).contains(&s) { 0.005 * (std::f64::consts::PI * (s - 5.0) / 0.3).sin() } else { 0.0 };
        [bump(s), 0.0, bump(s - car.wheelbase()), 0.0]
    }).collect();
    let lin = map.run(&inputs).unwrap();
    let scale = lin.states.iter().flat_map(|x| x.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in on.states.iter().zip(&lin.states) {
        for i in 0..14 {
            assert!((a[i] - b[i]).abs() <= 1e-10 * scale, "{i}: {} vs {}", a[i], b[i]);
        }
    }
}

#[test]
fn stops_and_progressive_damper_stiffen_the_suspension() {
    let mut car = FullCar::paper();
    car.nonlinear = Nonlinear { bump_gap: 0.005, bump_stiffness: 200_000.0, rebound_gap: 0.02, rebound_stiffness: 100_000.0, damper_quadratic: 2.0, ..Nonlinear::default() };
    assert!(car.linear_system().is_none());
    assert!(Simulator::new(&car, 0.001, Method::Exact).is_err());
    let base = bump_run(false, 0.05);
    let v = 80.0 / 3.6;
    let time: Vec<f64> = (0..1500).map(|k| k as f64 * 0.01 / v).collect();
    let l = car.wheelbase();
    let bump = |s: f64| if (5.0..5.3).contains(&s) { 0.05 * (std::f64::consts::PI * (s - 5.0) / 0.3).sin() } else { 0.0 };
    let inputs: Vec<[f64; 4]> = (0..1500).map(|k| {
        let s = k as f64 * 0.01;
        [bump(s), 0.0, bump(s - l), 0.0]
    }).collect();
    let stiff = simulate_stepped(&car, &inputs, &time, None, 4, Stop::never()).unwrap();
    let travel = |r: &rpms_core::Response<14, 4>| r.suspension_deflections.iter().map(|d| -d[0]).fold(0.0, f64::max);
    assert!(travel(&base) > 0.005, "the bump should close the gap: {}", travel(&base));
    assert!(travel(&stiff) < travel(&base), "{} vs {}", travel(&stiff), travel(&base));
}
