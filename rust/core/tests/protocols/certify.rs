//! Certification against its runs measured one at a time: however the
//! repeat runs of a device are grouped to be measured side by side, every
//! figure is the one the runs' own profiles give, bit for bit.

use rpms_core::metrics::iri::{iri, iri_filter};
use rpms_core::metrics::standards::filtered_correlation;
use rpms_core::protocols::certify::{Certification, DeviceOutcome, Protocol, Thresholds};
use rpms_core::{Draw, Stop};

use crate::common;

/// `devices` of `runs` runs each over two sections (the paper's half car
/// over 25 m at 60 km/h, then over the same road shifted), the paper's
/// sensors with an encoder scale error drawn per device (so the profiles
/// are resampled), lags searched within 2 cm.
fn certification(devices: u64, runs: u32) -> Certification {
    certification_with(devices, runs, true)
}

/// [`certification`], the encoder's scale error drawn per device when
/// `drawn_encoder`, else none (every device's runs then share one grid).
fn certification_with(devices: u64, runs: u32, drawn_encoder: bool) -> Certification {
    let z = |s: f64| 0.01 * (s * 1.3).sin() + 0.003 * (s * 7.7).sin() + 0.0005 * (s * 41.0).sin();
    let road = |shift: f64| -> Vec<[f64; 2]> {
        (0..=2500).map(|k| [z(k as f64 * 0.01 + shift + 2.36), z(k as f64 * 0.01 + shift)]).collect()
    };
    let (first, chain) = common::paper_case(&road(0.0), 20.0);
    let (second, _) = common::paper_case(&road(3.1), 20.0);
    let spec = if drawn_encoder {
        common::paper_spec().with("encoder_scale_error", Draw::Uniform { low: -0.01, high: 0.01 }).unwrap()
    } else {
        common::paper_spec()
    };
    let protocol = Protocol { devices, runs, seed: 11, max_lag_m: 0.02, thresholds: Thresholds::default() };
    Certification::new(vec![first, second], spec, chain, None, protocol).unwrap()
}

/// Each speed's figures of `outcome` from its runs' profiles, each
/// measured on its own ([`Certification::device_profiles`]), summed in run
/// (and pair) order.
fn assert_each_run_alone(cert: &Certification, outcome: &DeviceOutcome) {
    let profiles = cert.device_profiles(outcome.device, Stop::never()).unwrap();
    for (k, (speed, runs)) in outcome.speeds.iter().zip(&profiles).enumerate() {
        let dx = 0.01;
        let (reference, _) = cert.reference(k).unwrap();
        let reference = iri_filter(&reference.elevation, dx).unwrap();
        let filtered: Vec<Vec<f64>> = runs.iter().map(|p| iri_filter(&p.elevation, dx).unwrap()).collect();
        let correlate = |a: &[f64], b: &[f64]| {
            let n = a.len().min(b.len());
            filtered_correlation(&a[..n], &b[..n], 2).unwrap()
        };
        let iri: Vec<f64> = runs.iter().map(|p| iri(&p.elevation, dx, None).unwrap().total).collect();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&speed.iri), bits(&iri), "device {} speed {k}", outcome.device);
        let accuracies: Vec<f64> = filtered.iter().map(|f| correlate(f, &reference)).collect();
        let accuracy = accuracies.iter().sum::<f64>() / accuracies.len() as f64;
        assert_eq!(speed.accuracy.to_bits(), accuracy.to_bits());
        assert_eq!(speed.accuracy_min.to_bits(), accuracies.iter().copied().fold(f64::INFINITY, f64::min).to_bits());
        let n = filtered.len();
        let pairs: Vec<f64> = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).map(|(i, j)| correlate(&filtered[i], &filtered[j])).collect();
        let repeatability = pairs.iter().fold(0.0, |s, c| s + c) / pairs.len() as f64;
        assert_eq!(speed.repeatability.to_bits(), repeatability.to_bits());
    }
}

#[test]
fn runs_measured_side_by_side_give_each_run_s_own_figures() {
    // Groups of every lane count, one group or several, on one thread or
    // split over two (one device: the runs go over the threads).
    for runs in [2, 3, 5, 8, 9, 13, 17] {
        let cert = certification(3, runs);
        let all = cert.run_devices(0, 3, 1, Stop::never()).unwrap();
        for outcome in &all {
            assert_each_run_alone(&cert, outcome);
        }
        assert_eq!(cert.run_devices(0, 3, 2, Stop::never()).unwrap(), all, "{runs} runs");
        assert_eq!(cert.run_devices(1, 2, 2, Stop::never()).unwrap()[0], all[1], "{runs} runs");
        assert_eq!(cert.run_devices(2, 3, 1, Stop::never()).unwrap()[0], all[2], "{runs} runs");
    }
}

#[test]
fn devices_packed_into_lanes_give_each_device_s_own_figures() {
    // Devices whose runs share one grid go eight to a batch, their runs
    // eight to a group across devices: 11 devices make a full batch and a
    // short one, and with 3, 5 or 7 runs a device's runs straddle groups.
    // One device alone takes the device-by-device path.
    for runs in [2, 3, 5, 7, 8] {
        let cert = certification_with(11, runs, false);
        let all = cert.run_devices(0, 11, 1, Stop::never()).unwrap();
        for d in 0..11 {
            assert_eq!(cert.run_devices(d, d + 1, 1, Stop::never()).unwrap()[0], all[d as usize], "{runs} runs, device {d}");
        }
        for outcome in [&all[0], &all[7], &all[10]] {
            assert_each_run_alone(&cert, outcome);
        }
        assert_eq!(cert.run_devices(0, 11, 2, Stop::never()).unwrap(), all, "{runs} runs on two threads");
        assert_eq!(cert.run_devices(5, 11, 1, Stop::never()).unwrap(), all[5..], "{runs} runs from device 5");
    }
}
