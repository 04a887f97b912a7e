//! The energy ledger books each force's work as the integrator applies it
//! (plunge::physics::energy): the booked works equal the change of the half-step kinetic
//! energy to round-off on the paper scene at N = 100, and the contacts' integration error
//! (their discrete loss against their laws' dissipation) is first order in dt.

mod common;

use std::path::Path;

use common::{plunge_cmd, prepare_small_bed, run_ok, small_scene_path, TempDir};
use plunge_format::recording::Recording;
use plunge_tools::analysis::samples::{energy_samples, EnergySample};
use plunge_tools::analysis::analyse;

/// Half-step kinetic energy (with what sleeping took) less the booked works (J).
fn work_balance_j(e: &EnergySample) -> f64 {
    let booked = |x: Option<f64>| x.expect("the booked works are recorded");
    e.kinetic_j + e.rotational_j + booked(e.half_kick_j) + e.slept_j - booked(e.contact_work_j) - booked(e.gravity_work_j)
}

fn open(path: &Path) -> Recording {
    Recording::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_booked_works_equal_the_kinetic_energy_change_to_round_off_on_the_paper_scene() {
    let dir = TempDir::new("ledger-paper");
    let bed = dir.join("bed.mcap");
    run_ok("prepare", plunge_cmd(dir.path()).arg("prepare").arg("-o").arg(&bed));
    run_ok(
        "run",
        plunge_cmd(dir.path()).arg("run").arg("--bed").arg(&bed).args([
            "-v",
            "35",
            "--set",
            "time.steps_per_contact=100",
            "--set",
            "stop.time_cap_s=2e-3",
            "--sample-interval-s",
            "1e-5",
            "-o",
            "run.mcap",
        ]),
    );
    let path = dir.join("run.mcap");
    let samples = energy_samples(&open(&path)).expect("energy samples");
    assert!(samples.len() > 100, "{} samples", samples.len());
    let stats = analyse(&open(&path)).expect("analyse");
    let launch_j = stats.launch_energy_j;
    let start = work_balance_j(&samples[0]);
    let worst = samples.iter().map(|e| (work_balance_j(e) - start).abs() / launch_j).fold(0.0, f64::max);
    // The works are not small: the contacts take most of the launch energy within 2 ms.
    let contact_work_j = samples.last().and_then(|e| e.contact_work_j).expect("booked");
    assert!(-contact_work_j > 0.5 * launch_j, "contact work {contact_work_j} J of a launch of {launch_j} J");
    // Round-off: ≈ 1e-14 of the launch energy is what ~10⁵ steps of sums over 2051 discs
    // leave (4e-15 measured); the old ledger's balance is off by 5.5 % here.
    assert!(worst < 1e-12, "the work balance moved by {worst:e} of the launch energy");
    assert!(stats.energy_balance_error > 0.01, "the dissipation-booked balance error: {}", stats.energy_balance_error);
}

#[test]
fn the_contacts_integration_error_is_first_order_in_the_step() {
    let dir = TempDir::new("ledger-order");
    let small = small_scene_path();
    let bed = prepare_small_bed(&dir);
    let error = |n: u32| {
        let name = format!("n{n}.mcap");
        run_ok(
            &name,
            plunge_cmd(dir.path()).arg("run").arg("--scene").arg(&small).arg("--bed").arg(&bed).args([
                "-v",
                "20",
                "--set",
                &format!("time.steps_per_contact={n}"),
                "--set",
                "stop.time_cap_s=2e-3",
                "--set",
                "stop.arrest_window_s=1",
                "-o",
                &name,
            ]),
        );
        let stats = analyse(&open(&dir.join(&name))).expect("analyse");
        assert!(stats.work_balance_error.expect("booked") < 1e-12, "N = {n}: {:?}", stats.work_balance_error);
        stats.contact_integration_error.expect("booked")
    };
    let errors: Vec<f64> = [50, 100, 200].into_iter().map(error).collect();
    // Halved with the step (measured: −11.4 %, −5.7 %, −2.9 % of the launch energy): the
    // laws' dissipation, booked at the half-step velocities, runs ahead of the discrete loss.
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((1.8..2.2).contains(&ratio), "errors {errors:?}: ratio {ratio}");
    }
    assert!(errors[1] < -0.01, "{errors:?}");
}
