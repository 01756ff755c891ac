//! Cancellation ([`rpms_core::Stop`]) of the core's long calls, their
//! fallible allocations, and the certification's results for any split of
//! its work.

#[path = "../common/mod.rs"]
mod common;

use std::sync::atomic::AtomicBool;

use rpms_core::protocols::calibration::{BlockCheck, BounceCheck, Calibration, FlipCheck};
use rpms_core::protocols::certify::{Certification, Protocol, Thresholds};
use rpms_core::streams::{calibration_rng, run_rng};
use rpms_core::stop::POLL_SAMPLES;
use rpms_core::{simulate_stepped, Batch, Case, Chain, Error, HalfCar, Method, Response, SensorSpec, Sensors, Simulator, Stop};

/// The paper's half car over 25 m at 60 km/h on a three-sine road, and the
/// paper's chain.
fn paper_case() -> (Case, Chain) {
    let dx = 0.01;
    let z = |s: f64| 0.01 * (s * 1.3).sin() + 0.003 * (s * 7.7).sin() + 0.0005 * (s * 41.0).sin();
    let inputs: Vec<[f64; 2]> = (0..=2500).map(|k| [z(k as f64 * dx + 2.36), z(k as f64 * dx)]).collect();
    common::paper_case(&inputs, 20.0)
}


/// `devices` of `runs` runs each, lags searched within 2 cm (a short search
/// keeps the many pairs quick).
fn certification(devices: u64, runs: u32, calibration: Option<Calibration>) -> Certification {
    let (case, chain) = paper_case();
    let protocol = Protocol { devices, runs, seed: 3, max_lag_m: 0.02, thresholds: Thresholds::default() };
    Certification::new(vec![case], common::paper_spec(), chain, calibration, protocol).unwrap()
}

/// A device of the terms' defaults (a working laser and accelerometer).
fn device() -> Sensors {
    SensorSpec::default().draw(&mut run_rng(0, 0))
}

fn raised() -> AtomicBool {
    AtomicBool::new(true)
}

#[test]
fn a_raised_flag_stops_every_long_call() {
    let flag = raised();
    let stop = Stop::on(&flag);
    let (case, chain) = paper_case();
    let batch = Batch::new(vec![case], common::paper_spec(), chain, 40, 1).unwrap();
    assert_eq!(batch.run_range(0, 40, 2, stop), Err(Error::Cancelled));
    let calibrated = batch.clone().with_calibration(Calibration::operator(), stop);
    assert_eq!(calibrated.unwrap_err(), Error::Cancelled);

    let cert = certification(2, 3, None);
    assert_eq!(cert.run_devices(0, 2, 2, stop), Err(Error::Cancelled));
    assert_eq!(cert.device_profiles(0, stop), Err(Error::Cancelled));

    let device = device();
    for cal in [
        Calibration::operator(),
        Calibration { laser: Some(BlockCheck::default()), ..Calibration::default() },
        Calibration { accelerometer: Some(FlipCheck::default()), ..Calibration::default() },
        Calibration { bounce: Some(BounceCheck::default()), ..Calibration::default() },
    ] {
        assert_eq!(cal.calibrate(&device, &mut calibration_rng(0, 0), stop), Err(Error::Cancelled));
    }
    assert_eq!(BlockCheck::default().test(&device, 0, 0, stop), Err(Error::Cancelled));
    assert_eq!(BounceCheck::default().test(&device, 0, 0, stop), Err(Error::Cancelled));
}

/// A flag raised from another thread stops a flip of 3 x 10^9 samples per
/// orientation (about 40 s of work in a release build) within a poll.
/// A single run stops too: the vehicle's step maps poll between blocks of
/// steps, and a run's response between its passes.
#[test]
fn a_raised_flag_stops_a_long_vehicle_run() {
    let flag = raised();
    let car = HalfCar::paper();
    let dt = 0.01 / (60.0 / 3.6);
    let long: Vec<[f64; 2]> = (0..POLL_SAMPLES + 10).map(|k| [1e-3 * (k as f64 * 0.01).sin(), 0.0]).collect();
    let sim = Simulator::new(&car, dt, Method::Rk4).unwrap();
    let mut out = Response::default();
    assert_eq!(sim.run_into(&long, &mut out, Stop::on(&flag)), Err(Error::Cancelled));
    let time: Vec<f64> = (0..long.len()).map(|k| k as f64 * dt).collect();
    let stepped = simulate_stepped(&car, &long, &time, None, 1, Stop::on(&flag));
    assert_eq!(stepped.err(), Some(Error::Cancelled));
    sim.run_into(&long, &mut out, Stop::never()).unwrap();
    assert_eq!(out.states.len(), long.len());
}

#[test]
fn a_flag_raised_while_a_check_runs_stops_it() {
    let flag = AtomicBool::new(false);
    let huge = Calibration { accelerometer: Some(FlipCheck { samples: 3_000_000_000 }), ..Calibration::default() };
    let device = device();
    let started = std::time::Instant::now();
    let out = std::thread::scope(|s| {
        let worker = s.spawn(|| huge.calibrate(&device, &mut calibration_rng(0, 0), Stop::on(&flag)));
        std::thread::sleep(std::time::Duration::from_millis(200));
        flag.store(true, std::sync::atomic::Ordering::Relaxed);
        worker.join().unwrap()
    });
    assert_eq!(out, Err(Error::Cancelled));
    // Generous: a debug build on a busy machine.
    assert!(started.elapsed().as_secs_f64() < 10.0, "took {:?}", started.elapsed());
}

#[test]
fn a_check_of_more_samples_than_a_day_records_is_refused_by_name() {
    let device = device();
    let flip = Calibration { accelerometer: Some(FlipCheck { samples: 1_000_000_000_000 }), ..Calibration::default() };
    let msg = flip.calibrate(&device, &mut calibration_rng(0, 0), Stop::never()).unwrap_err().to_string();
    assert!(msg.starts_with("accelerometer.samples: 1000000000000 is more than"), "{msg}");
    assert!(flip.check_sizes().is_err());
    let block = BlockCheck { readings: 1_000_000_000_000, ..BlockCheck::default() };
    let msg = block.test(&device, 0, 0, Stop::never()).unwrap_err().to_string();
    assert!(msg.starts_with("laser.readings:"), "{msg}");
    // Refused when the certification is built, before any device runs.
    let (case, chain) = paper_case();
    let protocol = Protocol { devices: 1, runs: 2, seed: 0, max_lag_m: 0.5, thresholds: Thresholds::default() };
    let msg = Certification::new(vec![case], common::paper_spec(), chain, Some(flip), protocol).unwrap_err().to_string();
    assert!(msg.starts_with("accelerometer.samples:"), "{msg}");
}

/// Allocations that grow with what the caller asks for are reserved
/// fallibly: far more than any machine has gives an error naming the
/// parameter, not an abort.
#[test]
fn work_larger_than_memory_is_refused_by_name() {
    let cert = certification(1, u32::MAX, None);
    let msg = cert.run_devices(0, 1, 1, Stop::never()).unwrap_err().to_string();
    assert!(msg.starts_with("repeat_runs: 4294967295 runs of a device keep"), "{msg}");

    let (case, chain) = paper_case();
    let draws = 1u64 << 50;
    let batch = Batch::new(vec![case], common::paper_spec(), chain, draws, 0).unwrap();
    let msg = batch.run_range(0, draws, 1, Stop::never()).unwrap_err().to_string();
    assert!(msg.starts_with("end: the results of runs"), "{msg}");

    let bounce = BounceCheck { length_m: 1e15, ..BounceCheck::default() };
    let msg = bounce.test(&device(), 0, 0, Stop::never()).unwrap_err().to_string();
    assert!(msg.starts_with("bounce.length_m:"), "{msg}");
}

/// Devices, runs and pairs split over threads (runs over more than one
/// block of the parallel measure) give the same bits as one thread, and a
/// device's outcome does not depend on the range it ran in.
#[test]
fn certification_results_do_not_depend_on_threads_or_ranges() {
    let cert = certification(2, 66, Some(Calibration::operator()));
    let one = cert.run_devices(0, 2, 1, Stop::never()).unwrap();
    assert_eq!(cert.run_devices(0, 2, 2, Stop::never()).unwrap(), one);
    assert_eq!(cert.run_devices(1, 2, 2, Stop::never()).unwrap()[0], one[1]);
    assert_eq!(one[0].speeds[0].iri.len(), 66);
    let profiles = cert.device_profiles(1, Stop::never()).unwrap();
    assert_eq!(profiles[0].len(), 66);
}
