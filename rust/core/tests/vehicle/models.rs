//! Vehicle models against answers derived independently of the code.

use rpms_core::nalgebra::{DMatrix, DVector, SymmetricEigen};
use rpms_core::{modes, Error, HalfCar, QuarterCar, VehicleModel};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The modes docs/model.md, section 2, states (4 significant figures).
#[test]
fn paper_car_modes_match_the_documented_table() {
    let sys = HalfCar::paper().linear_system().unwrap();
    let m = modes(&sys.a);
    assert_eq!(m.len(), 4);
    let natural = [0.8074, 0.9863, 7.953, 8.010];
    let zeta = [0.1912, 0.2497, 0.4591, 0.5196];
    let damped = [0.7925, 0.9551, 7.065, 6.844];
    for i in 0..4 {
        // Half a unit in the 4th significant figure.
        assert!(rel(m[i].natural_hz, natural[i]) < 7e-4, "mode {i}: {:?}", m[i]);
        assert!(rel(m[i].damping_ratio, zeta[i]) < 7e-4, "mode {i}: {:?}", m[i]);
        assert!(rel(m[i].damped_hz, damped[i]) < 7e-4, "mode {i}: {:?}", m[i]);
    }
}

#[test]
fn paper_car_undamped_frequencies_match_the_documented_table() {
    let so = HalfCar::paper().second_order();
    // Symmetric form M^-1/2 K M^-1/2 (M is diagonal).
    let inv_sqrt = DMatrix::from_diagonal(&so.m.diagonal().map(|v| 1.0 / v.sqrt()));
    let sym = &inv_sqrt * &so.k * &inv_sqrt;
    let mut f: Vec<f64> = SymmetricEigen::new(sym)
        .eigenvalues
        .iter()
        .map(|w2| w2.sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    f.sort_by(f64::total_cmp);
    for (got, want) in f.iter().zip([0.7963, 0.9676, 8.098, 8.131]) {
        assert!(rel(*got, want) < 7e-4, "{got} vs {want}");
    }
}

#[test]
fn stiffness_and_damping_are_symmetric() {
    let so = HalfCar::paper().second_order();
    assert_eq!(so.k, so.k.transpose());
    assert_eq!(so.c, so.c.transpose());
}

/// The force-balance derivative and the matrix form are written separately;
/// they must agree.
fn check_derivative_matches_matrices<const S: usize, const U: usize>(model: &impl VehicleModel<S, U>) {
    let sys = model.linear_system().unwrap();
    for trial in 0..5 {
        let x: [f64; S] = std::array::from_fn(|i| ((i * 7 + trial * 3) as f64).sin() * 0.01);
        let y: [f64; U] = std::array::from_fn(|i| ((i + trial) as f64).cos() * 0.02);
        let yd: [f64; U] = std::array::from_fn(|i| ((i * 5 + trial) as f64).sin() * 0.3);
        let want = &sys.a * DVector::from_column_slice(&x)
            + &sys.b * DVector::from_column_slice(&y)
            + &sys.e * DVector::from_column_slice(&yd);
        let got = model.derivative(&x, &y, &yd);
        let scale = want.amax();
        for i in 0..S {
            assert!((got[i] - want[i]).abs() <= 1e-13 * scale, "state {i}: {} vs {}", got[i], want[i]);
        }
    }
}

#[test]
fn derivative_matches_state_space() {
    check_derivative_matches_matrices(&HalfCar::paper());
    check_derivative_matches_matrices(&QuarterCar::paper_front());
}

#[test]
fn quarter_car_undamped_frequencies_are_textbook() {
    // Two-mass chain: eigenvalues of M^-1 K, closed form of a 2x2 quadratic.
    let q = QuarterCar { ms: 300.0, mu: 40.0, ks: 20_000.0, cs: 0.0, kt: 180_000.0, ct: 0.0 };
    let (a, b, c) = (q.ms * q.mu, -(q.ks * q.mu + (q.ks + q.kt) * q.ms), q.ks * q.kt);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let w2 = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)];
    let m = modes(&q.linear_system().unwrap().a);
    for i in 0..2 {
        let want = w2[i].sqrt() / (2.0 * std::f64::consts::PI);
        assert!(rel(m[i].natural_hz, want) < 1e-10);
        assert!(m[i].damping_ratio.abs() < 1e-10);
    }
}

#[test]
fn static_state_is_rigid_body_position_on_two_supports() {
    // Front wheel raised by h, rear on the ground: the support is statically
    // determinate, so springs are unloaded and the body pivots rigidly.
    let car = HalfCar::paper();
    let h = 0.05;
    let x = car.static_state(&[h, 0.0]).unwrap();
    let l = car.wheelbase();
    let want = [h, 0.0, h * car.b / l, h / l, 0.0, 0.0, 0.0, 0.0];
    for i in 0..8 {
        assert!((x[i] - want[i]).abs() < 1e-15, "state {i}: {} vs {}", x[i], want[i]);
    }
    assert!(car.suspension_deflections(&x).iter().all(|d| d.abs() < 1e-15));
}

#[test]
fn static_tyre_loads_carry_the_whole_car() {
    let car = HalfCar::paper();
    let total: f64 = car.static_tyre_loads().iter().sum();
    let want = (car.m1 + car.m2 + car.m3) * rpms_core::GRAVITY;
    assert!(rel(total, want) < 1e-14);
}

#[test]
fn bad_parameters_are_named() {
    let mut car = HalfCar::paper();
    car.m3 = -1.0;
    match car.validate() {
        Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "m3"),
        other => panic!("{other:?}"),
    }
    let mut car = HalfCar::paper();
    car.cr2 = f64::NAN;
    let err = car.validate().unwrap_err();
    assert!(err.to_string().starts_with("cr2: must be finite"), "{err}");
    let mut q = QuarterCar::paper_front();
    q.ct = -5.0;
    assert!(q.validate().unwrap_err().to_string().starts_with("ct: must not be negative"));
}
