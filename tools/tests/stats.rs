//! `analysis::analyse` and `stats::group_stats` on synthetic impact recordings written here
//! with `mcap::Writer` and the `plunge_schemas` builders, laid out like the simulator's own
//! (metadata records `scene`, `run`, optional `outcome`; zstd chunks; each particle frame in a
//! chunk of its own), from prescribed trajectories whose statistics are known exactly.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use flatbuffers::FlatBufferBuilder;
use plunge_schemas::{plunge as pb, schema, topics, MESSAGE_ENCODING, SCHEMA_ENCODING};
use plunge_format::descent::StopReason;
use plunge_tools::analysis::surface::SurfaceDefinition;
use plunge_tools::analysis::{analyse, analyse_in_full_with, RunStats};
use plunge_format::recording::Recording;
use plunge_tools::stats::{group_stats, t95, FitOptions, Interval};

// ---------------------------------------------------------------------------------------
// Deterministic noise.

/// SplitMix64: a fixed, platform-independent stream of pseudo-random numbers.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [−1, 1).
    fn symmetric(&mut self) -> f64 {
        2.0 * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}

// ---------------------------------------------------------------------------------------
// The scene: what the metadata says.

const GRAVITY: f64 = 9.81;
const BED_RADIUS_M: f64 = 0.0005;
const GRAIN_D_M: f64 = 2.0 * BED_RADIUS_M;
const COLUMNS: usize = 20;
const BOX_WIDTH_M: f64 = COLUMNS as f64 * GRAIN_D_M;
const LAYERS: usize = 50;
const SURFACE_M: f64 = LAYERS as f64 * GRAIN_D_M;
const PROJECTILE_RADIUS_M: f64 = 0.002;
const DENSITY: f64 = 7800.0;
const IMPACT_X_M: f64 = 0.0103; // column 10
const ARREST_FRACTION: f64 = 0.01;
const ARREST_WINDOW_S: f64 = 5e-4;
const CONTACT_TIME_BED_BED_S: f64 = 2e-5;
const CONTACT_TIME_PROJECTILE_BED_S: f64 = 1.5e-5;
/// Upward speed after the turning point (a slow rebound, above −fraction × v0).
const REBOUND_M_PER_S: f64 = 0.02;

/// 2D mass (per unit thickness): ρ π R².
fn mass_kg() -> f64 {
    DENSITY * std::f64::consts::PI * PROJECTILE_RADIUS_M * PROJECTILE_RADIUS_M
}

#[derive(Clone, Debug)]
struct Scene {
    speed: f64,
    seed: u64,
    overlap_threshold: f64,
    outcome: Option<&'static str>,
    /// More `scene` keys (another experiment's).
    extra: Vec<(&'static str, &'static str)>,
}

impl Scene {
    fn new(speed: f64, seed: u64) -> Self {
        Self { speed, seed, overlap_threshold: 0.05, outcome: None, extra: Vec::new() }
    }

    fn metadata(&self) -> Vec<(String, BTreeMap<String, String>)> {
        let map = |kv: &[(&str, String)]| kv.iter().map(|(k, v)| (k.to_string(), v.clone())).collect::<BTreeMap<_, _>>();
        let scene = map(&[
            ("projectile.impact_speed_m_per_s", self.speed.to_string()),
            ("projectile.radius_m", PROJECTILE_RADIUS_M.to_string()),
            ("projectile.density_kg_per_m3", DENSITY.to_string()),
            ("projectile.mass_kg", mass_kg().to_string()),
            ("projectile.impact_x_m", IMPACT_X_M.to_string()),
            ("seed", self.seed.to_string()),
            ("bed.radius_m", BED_RADIUS_M.to_string()),
            ("box.width_m", BOX_WIDTH_M.to_string()),
            ("gravity_m_per_s2", format!("[0.0,{}]", -GRAVITY)),
            ("derived.bed_bed.contact_time_s", CONTACT_TIME_BED_BED_S.to_string()),
            ("derived.projectile_bed.contact_time_s", CONTACT_TIME_PROJECTILE_BED_S.to_string()),
            ("stop.arrest_velocity_fraction", ARREST_FRACTION.to_string()),
            ("stop.arrest_window_s", ARREST_WINDOW_S.to_string()),
            ("stop.time_cap_s", "1.0".to_string()),
            ("stop.overlap_warning_ratio", self.overlap_threshold.to_string()),
        ]);
        let mut scene = scene;
        scene.extend(self.extra.iter().map(|(k, v)| (k.to_string(), v.to_string())));
        let run = map(&[("surface_height_m", SURFACE_M.to_string()), ("kind", "impact".to_string())]);
        let mut out = vec![("scene".to_string(), scene), ("run".to_string(), run)];
        if let Some(reason) = self.outcome {
            out.push(("outcome".to_string(), map(&[("stop_reason", reason.to_string())])));
        }
        out
    }

    fn launch_energy_j(&self) -> f64 {
        0.5 * mass_kg() * self.speed * self.speed
    }
}

// ---------------------------------------------------------------------------------------
// Trajectories.

/// A point of the descent in contact: time, downward speed, depth, deceleration (m/s², > 0
/// slowing down). The recorded force is m·(deceleration + g), so force/m − g gives it back.
#[derive(Clone, Copy, Debug)]
struct Point {
    t: f64,
    v: f64,
    depth: f64,
    decel: f64,
}

/// One `/projectile/state` sample.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    vy: f64,
    force_y: f64,
    contacts: u32,
    depth: f64,
}

/// Drag law −dv/dt = αv² + βv + γ.
#[derive(Clone, Copy, Debug)]
struct Law {
    alpha: f64,
    beta: f64,
    gamma: f64,
}

impl Law {
    fn decel(&self, v: f64) -> f64 {
        self.alpha * v * v + self.beta * v + self.gamma
    }
}

/// Pre-contact free fall: samples every `dt` from t = 0, reaching v0 at the surface at
/// t_c = n·dt (returned).
fn free_fall(v0: f64, n: usize, dt: f64) -> (Vec<Sample>, f64) {
    let t_c = n as f64 * dt;
    let samples = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            let tau = t_c - t;
            Sample { t, vy: -(v0 - GRAVITY * tau), force_y: 0.0, contacts: 0, depth: -(v0 * tau - 0.5 * GRAVITY * tau * tau) }
        })
        .collect();
    (samples, t_c)
}

/// RK4 of (v, depth) under `law` from v0 at `t_c` with step `dt`, to v = 0 exactly: the last
/// step is shortened (by bisection) so that it ends where v vanishes.
fn poncelet(law: Law, v0: f64, t_c: f64, dt: f64) -> Vec<Point> {
    let rk4 = |v: f64, z: f64, h: f64| {
        let f = |v: f64| -law.decel(v);
        let (k1, l1) = (f(v), v);
        let (k2, l2) = (f(v + 0.5 * h * k1), v + 0.5 * h * k1);
        let (k3, l3) = (f(v + 0.5 * h * k2), v + 0.5 * h * k2);
        let (k4, l4) = (f(v + h * k3), v + h * k3);
        (v + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), z + h / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4))
    };
    let (mut v, mut z) = (v0, 0.0);
    let mut out = Vec::new();
    for k in 0.. {
        let t = t_c + k as f64 * dt;
        out.push(Point { t, v, depth: z, decel: law.decel(v) });
        let (v1, z1) = rk4(v, z, dt);
        if v1 > 0.0 {
            (v, z) = (v1, z1);
            continue;
        }
        let (mut lo, mut hi) = (0.0, dt);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if rk4(v, z, mid).0 > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (_, z_end) = rk4(v, z, hi);
        out.push(Point { t: t + hi, v: 0.0, depth: z_end, decel: law.decel(0.0) });
        break;
    }
    out
}

/// Constant deceleration v0²/(2·depth) from v0 at `t_c` to rest at exactly `depth`, in `n` steps.
fn constant_deceleration(v0: f64, depth: f64, t_c: f64, n: usize) -> Vec<Point> {
    let a = v0 * v0 / (2.0 * depth);
    let duration = 2.0 * depth / v0;
    (0..=n)
        .map(|k| {
            let tau = duration * k as f64 / n as f64;
            if k == n {
                Point { t: t_c + duration, v: 0.0, depth, decel: a }
            } else {
                Point { t: t_c + tau, v: v0 - a * tau, depth: v0 * tau - 0.5 * a * tau * tau, decel: a }
            }
        })
        .collect()
}

/// The whole projectile record: free fall, the descent (`noise(k)` multiplies the recorded
/// deceleration of descent point k), then a slow rebound at constant contact for four
/// arrest windows (so the descent ends), with `n_post` samples.
fn impact_samples(pre: Vec<Sample>, descent: &[Point], noise: &mut dyn FnMut(usize) -> f64, n_post: usize) -> Vec<Sample> {
    let m = mass_kg();
    let mut out = pre;
    for (k, p) in descent.iter().enumerate() {
        let decel = p.decel * noise(k);
        out.push(Sample { t: p.t, vy: -p.v, force_y: m * (decel + GRAVITY), contacts: 3, depth: p.depth });
    }
    let last = *descent.last().expect("a descent");
    let dt_post = 4.0 * ARREST_WINDOW_S / n_post as f64;
    for j in 1..=n_post {
        let tau = j as f64 * dt_post;
        out.push(Sample {
            t: last.t + tau,
            vy: REBOUND_M_PER_S,
            force_y: m * GRAVITY,
            contacts: 2,
            depth: last.depth - REBOUND_M_PER_S * tau,
        });
    }
    out
}

// ---------------------------------------------------------------------------------------
// Energy samples and particle frames.

#[derive(Clone, Copy, Debug, Default)]
struct EnergyValues {
    t: f64,
    kinetic: f64,
    rotational: f64,
    elastic: f64,
    normal: f64,
    friction: f64,
    balance: f64,
    overlap: f64,
}

/// Two energy samples: launch (all the energy in the projectile) and end.
fn plain_energy(scene: &Scene, t_end: f64) -> Vec<EnergyValues> {
    let launch = scene.launch_energy_j();
    vec![
        EnergyValues { t: 0.0, kinetic: launch, overlap: 0.01, ..Default::default() },
        EnergyValues { t: t_end, kinetic: 0.1 * launch, normal: 0.5 * launch, friction: 0.4 * launch, overlap: 0.02, ..Default::default() },
    ]
}

/// A frame of the bed (column c lowered by `lowered(c)`) with the projectile last.
#[derive(Clone, Debug)]
struct FrameValues {
    t: f64,
    x: Vec<f32>,
    y: Vec<f32>,
    r: Vec<f32>,
}

fn bed_frame(t: f64, lowered: &dyn Fn(usize) -> f64, projectile_y: f64) -> FrameValues {
    let (mut x, mut y, mut r) = (Vec::new(), Vec::new(), Vec::new());
    for c in 0..COLUMNS {
        for j in 0..LAYERS {
            x.push(((c as f64 + 0.5) * GRAIN_D_M) as f32);
            y.push((BED_RADIUS_M + j as f64 * GRAIN_D_M - lowered(c)) as f32);
            r.push(BED_RADIUS_M as f32);
        }
    }
    x.push(IMPACT_X_M as f32);
    y.push(projectile_y as f32);
    r.push(PROJECTILE_RADIUS_M as f32);
    FrameValues { t, x, y, r }
}

/// First frame: the flat bed and the projectile above it; last: `lowered`, the projectile
/// resting on the surface just below its initial height (were it counted as bed, the
/// column under it would not look sunk).
fn frames(t_end: f64, lowered: &dyn Fn(usize) -> f64) -> Vec<FrameValues> {
    vec![
        bed_frame(0.0, &|_| 0.0, SURFACE_M + 3.0 * PROJECTILE_RADIUS_M),
        bed_frame(t_end, lowered, SURFACE_M - 0.2 * GRAIN_D_M - PROJECTILE_RADIUS_M),
    ]
}

// ---------------------------------------------------------------------------------------
// Writing and analysing a recording.

struct Fixture {
    scene: Scene,
    projectile: Vec<Sample>,
    energy: Vec<EnergyValues>,
    frames: Vec<FrameValues>,
}

/// A file under the temp directory, removed when dropped.
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn unique_path() -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    std::env::temp_dir().join(format!("plunge-tools-stats-test-{}-{nanos}-{n}.mcap", std::process::id()))
}

fn projectile_message(fbb: &mut FlatBufferBuilder<'_>, step: u64, s: &Sample) -> Vec<u8> {
    fbb.reset();
    let root = pb::ProjectileState::create(
        fbb,
        &pb::ProjectileStateArgs {
            step,
            time_s: s.t,
            x_m: IMPACT_X_M,
            y_m: SURFACE_M + PROJECTILE_RADIUS_M - s.depth,
            vx_m_per_s: 0.0,
            vy_m_per_s: s.vy,
            angle_rad: 0.0,
            omega_rad_per_s: 0.0,
            force_x_n: 0.0,
            force_y_n: s.force_y,
            torque_n_m: 0.0,
            contact_count: s.contacts,
            depth_m: s.depth,
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

fn energy_message(fbb: &mut FlatBufferBuilder<'_>, step: u64, e: &EnergyValues) -> Vec<u8> {
    fbb.reset();
    let root = pb::Energy::create(
        fbb,
        &pb::EnergyArgs {
            step,
            time_s: e.t,
            kinetic_j: e.kinetic,
            rotational_j: e.rotational,
            gravitational_j: -1.0,
            elastic_j: e.elastic,
            dissipated_normal_j: e.normal,
            dissipated_friction_j: e.friction,
            balance_error_j: e.balance,
            max_overlap_ratio: e.overlap,
            contact_count: 7,
            slept_j: 0.0,
            lever_arm_work_j: 0.0,
            // A recording of before the booked works.
            contact_work_j: None,
            gravity_work_j: None,
            half_kick_j: None,
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

fn frame_message(fbb: &mut FlatBufferBuilder<'_>, step: u64, f: &FrameValues) -> Vec<u8> {
    fbb.reset();
    let n = f.x.len();
    let ids: Vec<u32> = (0..n as u32).collect();
    let zeros = vec![0.0f32; n];
    let id = fbb.create_vector(&ids);
    let x_m = fbb.create_vector(&f.x);
    let y_m = fbb.create_vector(&f.y);
    let vx = fbb.create_vector(&zeros);
    let vy = fbb.create_vector(&zeros);
    let angle = fbb.create_vector(&zeros);
    let omega = fbb.create_vector(&zeros);
    let radius = fbb.create_vector(&f.r);
    let root = pb::ParticleFrame::create(
        fbb,
        &pb::ParticleFrameArgs {
            step,
            time_s: f.t,
            id: Some(id),
            x_m: Some(x_m),
            y_m: Some(y_m),
            vx_m_per_s: Some(vx),
            vy_m_per_s: Some(vy),
            angle_rad: Some(angle),
            omega_rad_per_s: Some(omega),
            radius_m: Some(radius),
        },
    );
    fbb.finish(root, None);
    fbb.finished_data().to_vec()
}

impl Fixture {
    /// Writes the recording as the simulator does: schemas and channels of every topic,
    /// metadata, then messages in time order, each particle frame in a chunk of its own.
    fn write(&self) -> TempFile {
        let file = TempFile(unique_path());
        let out = BufWriter::new(File::create(&file.0).expect("create the recording"));
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(64 * 1024))
            .create(out)
            .expect("mcap writer");
        let mut ids = BTreeMap::new();
        for (topic, info) in [
            (topics::PARTICLES_STATE, schema::PARTICLE_FRAME),
            (topics::PROJECTILE_STATE, schema::PROJECTILE_STATE),
            (topics::ENERGY, schema::ENERGY),
        ] {
            let schema_id = w.add_schema(info.name, SCHEMA_ENCODING, info.bfbs).expect("schema");
            ids.insert(topic, w.add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new()).expect("channel"));
        }
        for (name, metadata) in self.scene.metadata() {
            w.write_metadata(&mcap::records::Metadata { name, metadata }).expect("metadata");
        }
        let mut fbb = FlatBufferBuilder::new();
        // (time, order within a time, topic, payload)
        let mut messages: Vec<(f64, u8, &str, Vec<u8>)> = Vec::new();
        for (k, s) in self.projectile.iter().enumerate() {
            messages.push((s.t, 1, topics::PROJECTILE_STATE, projectile_message(&mut fbb, k as u64, s)));
        }
        for (k, e) in self.energy.iter().enumerate() {
            messages.push((e.t, 2, topics::ENERGY, energy_message(&mut fbb, k as u64, e)));
        }
        for (k, f) in self.frames.iter().enumerate() {
            messages.push((f.t, 0, topics::PARTICLES_STATE, frame_message(&mut fbb, k as u64, f)));
        }
        messages.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut sequences: BTreeMap<&str, u32> = BTreeMap::new();
        for (t, _, topic, data) in &messages {
            let sequence = sequences.entry(topic).or_insert(0);
            let log_time = (t * 1e9).round() as u64;
            let header = mcap::records::MessageHeader { channel_id: ids[topic], sequence: *sequence, log_time, publish_time: log_time };
            *sequence += 1;
            let frame = *topic == topics::PARTICLES_STATE;
            if frame {
                w.flush().expect("flush");
            }
            w.write_to_known_channel(&header, data).expect("message");
            if frame {
                w.flush().expect("flush");
            }
        }
        w.finish().expect("finish");
        file
    }

    fn analyse(&self) -> RunStats {
        let file = self.write();
        let rec = Recording::open(&file.0).expect("open");
        assert!(rec.is_finished());
        analyse(&rec).expect("analyse")
    }
}

fn close(actual: f64, expected: f64, relative: f64) -> bool {
    (actual - expected).abs() <= relative * expected.abs()
}

fn assert_close(what: &str, actual: f64, expected: f64, relative: f64) {
    assert!(close(actual, expected, relative), "{what}: {actual:e} vs {expected:e} (relative tolerance {relative:e})");
}

// ---------------------------------------------------------------------------------------
// 1. The Allen/Poncelet drag law, the first descent and the stop reason.

const LAW: Law = Law { alpha: 100.0, beta: 20.0, gamma: 500.0 };
const V0: f64 = 10.0;
const DT: f64 = 1e-6;

/// A Poncelet impact at V0 (5 free-fall samples every 10 µs, then RK4 with DT).
fn poncelet_fixture(scene: Scene, dt: f64, noise: &mut dyn FnMut(usize) -> f64) -> (Fixture, Vec<Point>) {
    let (pre, t_c) = free_fall(scene.speed, 5, 1e-5);
    let descent = poncelet(LAW, scene.speed, t_c, dt);
    let projectile = impact_samples(pre, &descent, noise, 200);
    let t_end = projectile.last().expect("samples").t;
    let energy = plain_energy(&scene, t_end);
    let frames = frames(t_end, &|_| 0.0);
    (Fixture { scene, projectile, energy, frames }, descent)
}

/// Inverse of a symmetric positive 3×3 matrix (cofactors).
fn inverse3(a: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    };
    let det: f64 = (0..3).map(|j| a[0][j] * c(0, j)).sum();
    let mut inv = [[0.0; 3]; 3];
    for (i, row) in inv.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = c(j, i) / det;
        }
    }
    inv
}

#[test]
fn poncelet_law_is_recovered_exactly_from_an_exact_descent() {
    let (fixture, descent) = poncelet_fixture(Scene::new(V0, 1), DT, &mut |_| 1.0);
    let s = fixture.analyse();
    let d = s.drag.expect("a drag fit");
    assert!(d.samples > 1000, "{} samples", d.samples);
    // Every descent point with v > 0 is used (the last one is at rest).
    assert_eq!(d.samples, descent.len() - 1);
    assert_close("alpha", d.alpha_per_m, LAW.alpha, 1e-6);
    assert_close("beta", d.beta_per_s, LAW.beta, 1e-6);
    assert_close("gamma", d.gamma_m_per_s2, LAW.gamma, 1e-6);
    assert!(d.relative_residual < 1e-9, "residual {:e}", d.relative_residual);

    // The deepest point is where v reaches 0; times are since the first sample (t = 0).
    let end = descent.last().expect("descent");
    assert!(end.depth > 0.01 && end.depth < SURFACE_M, "depth {}", end.depth);
    assert_eq!(s.max_depth_m, end.depth);
    assert_eq!(s.time_of_max_depth_s, end.t);
    assert_close("depth in grain diameters", s.max_depth_over_grain_diameter, end.depth / GRAIN_D_M, 1e-12);
    assert_eq!(s.first_contact_s, Some(descent[0].t));
    assert_eq!(s.stop_reason, StopReason::Arrested);
    // The rebound lifted it a little by the end.
    let last = fixture.projectile.last().expect("samples");
    assert_eq!(s.final_depth_m, last.depth);
    assert!(s.final_depth_m < s.max_depth_m);
    assert_eq!(s.final_time_s, last.t);

    // Peak deceleration: at contact, αv0² + βv0 + γ.
    assert_close("peak deceleration", s.peak_deceleration_m_per_s2, LAW.decel(V0), 1e-12);
    // Fr = v0² / (g D); M′ = min contact time · v0 / d.
    assert_close("Froude", s.froude_number, V0 * V0 / (GRAVITY * 2.0 * PROJECTILE_RADIUS_M), 1e-12);
    assert_close("contact number", s.contact_number, CONTACT_TIME_PROJECTILE_BED_S * V0 / GRAIN_D_M, 1e-12);
    assert_eq!(s.seed, 1);
    assert_eq!(s.impact_speed_m_per_s, V0);
    assert_eq!(s.projectile_diameter_m, 2.0 * PROJECTILE_RADIUS_M);
    assert_eq!(s.surface_height_m, SURFACE_M);
    assert_close("launch energy", s.launch_energy_j, 0.5 * mass_kg() * V0 * V0, 1e-12);
}

#[test]
fn poncelet_law_is_recovered_within_its_standard_errors_from_noisy_forces() {
    // Multiplicative noise 1 + 0.01·√3·u, u uniform on [−1, 1): zero mean, 1 % standard
    // deviation, independent between samples (fixed SplitMix64 seed).
    let mut rng = SplitMix64(0x5EED_0001);
    let factors: Vec<f64> = (0..100_000).map(|_| 1.0 + 0.01 * 3f64.sqrt() * rng.symmetric()).collect();
    let (fixture, descent) = poncelet_fixture(Scene::new(V0, 1), DT, &mut |k| factors[k]);
    let s = fixture.analyse();
    let d = s.drag.expect("a drag fit");

    // Tolerance: the fit is linear in the data, so its errors are sums of thousands of
    // independent noise terms: near Gaussian with the sandwich covariance
    // (AᵀA)⁻¹ Aᵀ diag(σᵢ²) A (AᵀA)⁻¹, σᵢ = 1 % of the deceleration, rows (v², v, 1).
    // 5 standard errors: a chance of a false failure below 1e-6 for each parameter.
    let used: Vec<&Point> = descent.iter().filter(|p| p.v > 0.0).collect();
    let (mut ata, mut meat) = ([[0.0; 3]; 3], [[0.0; 3]; 3]);
    for p in &used {
        let row = [p.v * p.v, p.v, 1.0];
        let sigma2 = (0.01 * p.decel).powi(2);
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
                meat[i][j] += sigma2 * row[i] * row[j];
            }
        }
    }
    let inv = inverse3(ata);
    let mut se = [0.0; 3];
    for (k, se) in se.iter_mut().enumerate() {
        let mut var = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                var += inv[k][i] * meat[i][j] * inv[j][k];
            }
        }
        *se = var.sqrt();
    }
    let fitted = [d.alpha_per_m, d.beta_per_s, d.gamma_m_per_s2];
    let truth = [LAW.alpha, LAW.beta, LAW.gamma];
    for (k, name) in ["alpha", "beta", "gamma"].iter().enumerate() {
        // The tolerance is tight enough to mean something (under a third of the parameter;
        // 0.6 % of α, 19 % of β — a small term here —, 0.6 % of γ) …
        assert!(5.0 * se[k] < 0.3 * truth[k], "{name}: standard error {:e} too large for a test", se[k]);
        // … and the fit lies inside it.
        assert!(
            (fitted[k] - truth[k]).abs() < 5.0 * se[k],
            "{name}: fitted {} vs {} (5 standard errors = {:e})",
            fitted[k],
            truth[k],
            5.0 * se[k]
        );
    }
    // The relative residual estimates the noise: √(Σ yᵢ²uᵢ² / Σ yᵢ²)·1 %, whose relative
    // standard deviation is ½√(Var(u²)/N_eff) with Var(u²) = 0.8 for the uniform law above
    // and N_eff = (Σy²)² / Σy⁴; the 3 fitted parameters absorb a further ~3/N. Tolerance:
    // 5 such standard deviations plus that bias.
    let (sy2, sy4) = used.iter().fold((0.0, 0.0), |(a, b), p| (a + p.decel.powi(2), b + p.decel.powi(4)));
    let n_eff = sy2 * sy2 / sy4;
    let tolerance = 5.0 * 0.5 * (0.8 / n_eff).sqrt() + 3.0 / used.len() as f64;
    assert!(tolerance < 0.2, "tolerance {tolerance}");
    assert!(
        (d.relative_residual / 0.01 - 1.0).abs() < tolerance,
        "residual {} vs 1 % (relative tolerance {tolerance})",
        d.relative_residual
    );
    // Noise on the force does not move the trajectory.
    assert_eq!(s.max_depth_m, descent.last().expect("descent").depth);
    assert_eq!(s.stop_reason, StopReason::Arrested);
}

#[test]
fn stop_reason_comes_from_the_outcome_else_from_the_samples() {
    // A recorded outcome wins over the replay.
    let mut scene = Scene::new(V0, 1);
    scene.outcome = Some("bottomed_out");
    let (fixture, _) = poncelet_fixture(scene, 1e-5, &mut |_| 1.0);
    assert_eq!(fixture.analyse().stop_reason, StopReason::BottomedOut);

    // Without an outcome and without a rebound lasting the arrest window, the descent
    // never ends: not arrested.
    let (mut fixture, descent) = poncelet_fixture(Scene::new(V0, 1), 1e-5, &mut |_| 1.0);
    let end = descent.last().expect("descent").t;
    fixture.projectile.retain(|s| s.t <= end);
    let s = fixture.analyse();
    assert_eq!(s.stop_reason, StopReason::NotArrested);
    assert_eq!(s.max_depth_m, descent.last().expect("descent").depth);
}

// ---------------------------------------------------------------------------------------
// 2. and 3. Ensembles: power law with bootstrap CI, grouped statistics.

const SPEEDS: [f64; 4] = [5.0, 10.0, 20.0, 40.0];

/// A run of `scene` that decelerates uniformly to `depth` (m) after a short free fall.
fn descent_fixture(scene: Scene, depth: f64) -> Fixture {
    let v = scene.speed;
    let (pre, t_c) = free_fall(v, 3, 1e-5);
    let descent = constant_deceleration(v, depth, t_c, 100);
    let projectile = impact_samples(pre, &descent, &mut |_| 1.0, 40);
    let t_end = projectile.last().expect("samples").t;
    let energy = plain_energy(&scene, t_end);
    Fixture { scene, projectile, energy, frames: frames(t_end, &|_| 0.0) }
}
const SEEDS: [u64; 5] = [11, 12, 13, 14, 15];
const PREFACTOR: f64 = 0.002;
const EXPONENT: f64 = 0.5;

/// Runs at every speed × seed with max depth A·v^b·(1 + amplitude·u), u uniform on [−1, 1),
/// each analysed from its own recording (listed seed-major, so not sorted by speed).
fn power_law_runs(amplitude: f64) -> Vec<RunStats> {
    let mut rng = SplitMix64(0xD1CE);
    let mut runs = Vec::new();
    for seed in SEEDS {
        for v in SPEEDS.iter().rev() {
            let depth = PREFACTOR * v.powf(EXPONENT) * (1.0 + amplitude * rng.symmetric());
            let s = descent_fixture(Scene::new(*v, seed), depth).analyse();
            assert_eq!(s.max_depth_m, depth, "speed {v} seed {seed}");
            assert_eq!((s.seed, s.impact_speed_m_per_s), (seed, *v));
            assert_eq!(s.stop_reason, StopReason::Arrested);
            runs.push(s);
        }
    }
    runs
}

#[test]
fn power_law_exponent_and_its_bootstrap_interval() {
    // 5 % uniform noise per run (2.9 % standard deviation): the means of 5 seeds are good to
    // ~1.3 %, so over ln(40/5) ≈ 2.1 the exponent is good to ~0.01.
    let runs = power_law_runs(0.05);
    let refs: Vec<&RunStats> = runs.iter().collect();
    let g = group_stats("D = 4 mm", &refs, &FitOptions::default());
    assert_eq!(g.group, "D = 4 mm");
    let fit = g.fit.expect("a power-law fit");
    let Interval { low: lo, high: hi } = fit.exponent_ci95.expect("a bootstrap CI");
    assert!(lo <= fit.exponent && fit.exponent <= hi, "b = {} outside [{lo}, {hi}]", fit.exponent);
    assert!(lo <= EXPONENT && EXPONENT <= hi, "true b = {EXPONENT} outside [{lo}, {hi}]");
    // A real interval, not a vacuous one.
    assert!(hi - lo > 1e-3 && hi - lo < 0.1, "CI width {}", hi - lo);
    assert!((fit.exponent - EXPONENT).abs() < 0.05, "b = {}", fit.exponent);
    assert!(fit.r_squared > 0.99 && fit.r_squared <= 1.0, "R² = {}", fit.r_squared);

    // Without noise the fit is exact and every resample gives the same exponent.
    let runs = power_law_runs(0.0);
    let refs: Vec<&RunStats> = runs.iter().collect();
    let fit = group_stats("exact", &refs, &FitOptions::default()).fit.expect("a power-law fit");
    assert!((fit.exponent - EXPONENT).abs() < 1e-12, "b = {}", fit.exponent);
    assert!(close(fit.prefactor, PREFACTOR, 1e-11), "A = {}", fit.prefactor);
    assert!((fit.r_squared - 1.0).abs() < 1e-12, "R² = {}", fit.r_squared);
    let Interval { low: lo, high: hi } = fit.exponent_ci95.expect("a bootstrap CI");
    assert!((lo - EXPONENT).abs() < 1e-12 && (hi - EXPONENT).abs() < 1e-12, "CI [{lo}, {hi}]");
}

/// The bootstrap resamples beds, not seed labels: runs on one bed that carry different seeds
/// (CSV beds carry their scene's seed) resample together, as runs on one seed do; runs on two
/// beds that share a seed label resample apart.
#[test]
fn the_bootstrap_resamples_beds_by_their_content_not_their_seed_labels() {
    let runs = power_law_runs(0.05);
    let refs: Vec<&RunStats> = runs.iter().collect();
    let by_seed = group_stats("by seed", &refs, &FitOptions::default()).fit.expect("fit").exponent_ci95;
    // The same beds under content keys and other seed labels: the same interval.
    let relabelled: Vec<RunStats> =
        runs.iter().map(|r| RunStats { bed: format!("content of bed {}", r.seed), seed: 7, ..r.clone() }).collect();
    let refs: Vec<&RunStats> = relabelled.iter().collect();
    assert_eq!(group_stats("by bed", &refs, &FitOptions::default()).fit.expect("fit").exponent_ci95, by_seed);
    // All on one bed whatever their seeds: one bed, no interval.
    let one_bed: Vec<RunStats> = runs.iter().map(|r| RunStats { bed: "one bed".into(), ..r.clone() }).collect();
    let refs: Vec<&RunStats> = one_bed.iter().collect();
    assert_eq!(group_stats("one bed", &refs, &FitOptions::default()).fit.expect("fit").exponent_ci95, None);
}

/// Mean, sample std, 95 % CI half-width with t(0.975, 4) = 2.7764 (checked in `t95`'s own
/// test), by hand.
fn hand_point(depths: &[f64]) -> (f64, f64, f64) {
    assert_eq!(depths.len(), 5);
    let mean = depths.iter().sum::<f64>() / 5.0;
    let std = (depths.iter().map(|d| (d - mean) * (d - mean)).sum::<f64>() / 4.0).sqrt();
    (mean, std, t95(4) * std / 5f64.sqrt())
}

#[test]
fn grouped_statistics_match_a_hand_computation() {
    assert!((t95(4) - 2.776445105).abs() < 1e-6);
    let runs = power_law_runs(0.05);
    let refs: Vec<&RunStats> = runs.iter().collect();
    let g = group_stats("g", &refs, &FitOptions::default());
    assert_eq!(g.points.len(), SPEEDS.len());
    let mut means = Vec::new();
    for (p, v) in g.points.iter().zip(SPEEDS) {
        let depths: Vec<f64> = runs.iter().filter(|r| r.impact_speed_m_per_s == v).map(|r| r.max_depth_m).collect();
        let (mean, std, ci) = hand_point(&depths);
        assert_eq!(p.impact_speed_m_per_s, v);
        assert_eq!(p.runs, 5);
        assert_close("mean", p.mean_max_depth_m.expect("mean"), mean, 1e-12);
        assert_close("std", p.std_max_depth_m.expect("std"), std, 1e-12);
        assert_close("ci95", p.ci95_half_width_max_depth_m.expect("ci"), ci, 1e-12);
        assert!(std > 0.0);
        means.push(mean);
    }
    assert_eq!(g.local_slopes.len(), SPEEDS.len() - 1);
    for (k, slope) in g.local_slopes.iter().enumerate() {
        let (v1, v2) = (SPEEDS[k], SPEEDS[k + 1]);
        assert_close("slope speed", slope.geometric_mean_speed_m_per_s, (v1 * v2).sqrt(), 1e-12);
        assert_close("local slope", slope.exponent, (means[k + 1] / means[k]).ln() / (v2 / v1).ln(), 1e-12);
    }

    // Round numbers: depths 1…5 mm at 5 m/s and 2…6 mm at 10 m/s, given out of order.
    // Mean 3 mm, s = √2.5 mm, CI = t·√2.5/√5 = t/√2 mm (t = t(0.975, 4)); slope ln(4/3)/ln 2 at √50.
    let template = &runs[0];
    let mk = |v: f64, seed: u64, depth_mm: f64| RunStats {
        impact_speed_m_per_s: v,
        seed,
        bed: format!("seed {seed}"),
        max_depth_m: depth_mm * 1e-3,
        ..template.clone()
    };
    let round: Vec<RunStats> = [3.0, 1.0, 5.0, 2.0, 4.0]
        .iter()
        .enumerate()
        .flat_map(|(k, d)| [mk(10.0, k as u64, d + 1.0), mk(5.0, k as u64, *d)])
        .collect();
    let refs: Vec<&RunStats> = round.iter().collect();
    let g = group_stats("round", &refs, &FitOptions::default());
    let p = &g.points[0];
    assert_eq!((p.impact_speed_m_per_s, p.runs), (5.0, 5));
    assert_close("mean", p.mean_max_depth_m.expect("mean"), 3e-3, 1e-12);
    assert_close("std", p.std_max_depth_m.expect("std"), 2.5f64.sqrt() * 1e-3, 1e-12);
    assert_close("ci95", p.ci95_half_width_max_depth_m.expect("ci"), t95(4) / 2f64.sqrt() * 1e-3, 1e-12);
    assert_close("mean at 10 m/s", g.points[1].mean_max_depth_m.expect("mean"), 4e-3, 1e-12);
    assert_eq!(g.local_slopes.len(), 1);
    assert_close("slope speed", g.local_slopes[0].geometric_mean_speed_m_per_s, 50f64.sqrt(), 1e-12);
    assert_close("local slope", g.local_slopes[0].exponent, (4.0f64 / 3.0).ln() / 2f64.ln(), 1e-12);
}

#[test]
fn runs_the_rest_rule_ended_at_rest_or_on_a_rebound_are_measured_depths() {
    let runs = power_law_runs(0.0);
    let mut judged = runs.clone();
    for r in judged.iter_mut() {
        r.stop_reason = if r.seed % 2 == 0 { StopReason::AtRest } else { StopReason::Rebounded };
    }
    let (plain, judged): (Vec<&RunStats>, Vec<&RunStats>) = (runs.iter().collect(), judged.iter().collect());
    let (a, b) = (group_stats("g", &plain, &FitOptions::default()), group_stats("g", &judged, &FitOptions::default()));
    for (p, q) in a.points.iter().zip(&b.points) {
        assert_eq!((q.arrested, q.not_arrested, q.mean_is_lower_bound, q.in_fit), (p.arrested, 0, false, true), "{} m/s", q.impact_speed_m_per_s);
        assert_eq!(q.mean_max_depth_m, p.mean_max_depth_m);
    }
    assert_eq!(a.fit.map(|f| f.exponent), b.fit.map(|f| f.exponent));
}

#[test]
fn censored_runs_make_a_mean_a_lower_bound_kept_out_of_the_fit() {
    let runs = power_law_runs(0.0);
    // The 40 m/s run of seed 11 hit the time cap at a tenth of its depth, and the 20 m/s run of
    // seed 12 bottomed out 50 % deeper: neither depth is a measurement.
    let mut spoilt = runs.clone();
    for r in spoilt.iter_mut() {
        if (r.impact_speed_m_per_s, r.seed) == (40.0, 11) {
            r.stop_reason = StopReason::NotArrested;
            r.max_depth_m *= 0.1;
        }
        if (r.impact_speed_m_per_s, r.seed) == (20.0, 12) {
            r.stop_reason = StopReason::BottomedOut;
            r.max_depth_m *= 1.5;
        }
    }
    let refs: Vec<&RunStats> = spoilt.iter().collect();
    let g = group_stats("g", &refs, &FitOptions::default());
    let at = |v: f64| g.points.iter().find(|p| p.impact_speed_m_per_s == v).expect("point");
    for v in [40.0, 20.0] {
        let p = at(v);
        assert_eq!((p.runs, p.arrested, p.not_arrested, p.mean_is_lower_bound, p.in_fit), (5, 4, 1, true, false), "{v} m/s");
    }
    let p5 = at(5.0);
    assert_eq!((p5.runs, p5.arrested, p5.not_arrested, p5.mean_is_lower_bound, p5.in_fit), (5, 5, 0, false, true));
    // The censored cell's mean is over every run, each censored one at its stopping depth.
    let all_at_40: Vec<f64> = spoilt.iter().filter(|r| r.impact_speed_m_per_s == 40.0).map(|r| r.max_depth_m).collect();
    assert_close("bound at 40 m/s", at(40.0).mean_max_depth_m.expect("mean"), all_at_40.iter().sum::<f64>() / 5.0, 1e-12);
    // The fit takes the uncensored speeds only, exact on noise-free runs; the censored slopes are flagged.
    let fit = g.fit.expect("fit");
    assert_eq!((fit.points, fit.speed_range_m_per_s), (2, (5.0, 10.0)));
    assert!((fit.exponent - EXPONENT).abs() < 1e-12, "b = {}", fit.exponent);
    assert_eq!(g.local_slopes.iter().map(|s| s.censored).collect::<Vec<_>>(), [false, true, true]);

    // Asked to, the bounds are averaged in as depths, and the fit moves.
    let options = FitOptions { include_not_arrested: true, ..FitOptions::default() };
    let g = group_stats("g", &refs, &options);
    let p40 = g.points.iter().find(|p| p.impact_speed_m_per_s == 40.0).expect("point");
    assert_eq!((p40.runs, p40.not_arrested, p40.mean_is_lower_bound, p40.in_fit), (5, 1, false, true));
    assert!((g.fit.expect("fit").exponent - EXPONENT).abs() > 0.01);

    // A speed whose every run was interrupted has no mean, no CI and is not fitted.
    for r in spoilt.iter_mut().filter(|r| r.impact_speed_m_per_s == 5.0) {
        r.stop_reason = StopReason::Interrupted;
    }
    let refs: Vec<&RunStats> = spoilt.iter().collect();
    let g = group_stats("g", &refs, &FitOptions::default());
    let p5 = &g.points[0];
    assert_eq!((p5.impact_speed_m_per_s, p5.runs, p5.not_arrested, p5.in_fit), (5.0, 0, 5, false));
    assert_eq!((p5.mean_max_depth_m, p5.ci95_half_width_max_depth_m), (None, None));
}

/// Issue 35: a cell where the deepest run is still sinking at the cap does not report a lower
/// mean than the same cell with that run arrested at the same depth (averaging the arrested
/// runs alone did: the censored run's depth, the largest, was dropped).
#[test]
fn a_censored_deepest_run_does_not_lower_its_cells_mean() {
    let runs = power_law_runs(0.05);
    let deepest = runs.iter().filter(|r| r.impact_speed_m_per_s == 20.0).max_by(|a, b| a.max_depth_m.total_cmp(&b.max_depth_m)).expect("a run").seed;
    let mut censored = runs.clone();
    for r in censored.iter_mut().filter(|r| r.impact_speed_m_per_s == 20.0 && r.seed == deepest) {
        r.stop_reason = StopReason::NotArrested;
    }
    let mean_at_20 = |runs: &[RunStats]| {
        let refs: Vec<&RunStats> = runs.iter().collect();
        let g = group_stats("g", &refs, &FitOptions::default());
        let p = g.points.iter().find(|p| p.impact_speed_m_per_s == 20.0).expect("point").clone();
        p
    };
    let (with_arrest, with_censoring) = (mean_at_20(&runs), mean_at_20(&censored));
    assert!(with_censoring.mean_max_depth_m.expect("mean") >= with_arrest.mean_max_depth_m.expect("mean"));
    assert!(with_censoring.mean_is_lower_bound && !with_censoring.in_fit && !with_arrest.mean_is_lower_bound);
    let arrested_only: Vec<f64> = censored.iter().filter(|r| r.impact_speed_m_per_s == 20.0 && r.seed != deepest).map(|r| r.max_depth_m).collect();
    assert!(arrested_only.iter().sum::<f64>() / (arrested_only.len() as f64) < with_arrest.mean_max_depth_m.expect("mean"), "the old mean was biased low");
}

#[test]
fn the_fit_speed_range_selects_points_and_a_one_run_point_has_no_ci() {
    let runs = power_law_runs(0.05);
    let refs: Vec<&RunStats> = runs.iter().collect();
    let options = FitOptions { min_speed_m_per_s: Some(10.0), max_speed_m_per_s: Some(20.0), ..FitOptions::default() };
    let g = group_stats("g", &refs, &options);
    let in_fit: Vec<f64> = g.points.iter().filter(|p| p.in_fit).map(|p| p.impact_speed_m_per_s).collect();
    assert_eq!(in_fit, vec![10.0, 20.0]);
    assert_eq!(g.points.len(), 4, "the table keeps every speed");
    let fit = g.fit.expect("fit");
    assert_eq!((fit.points, fit.speed_range_m_per_s), (2, (10.0, 20.0)));
    // Two points: the fit is the line through their means.
    let (m10, m20) = (g.points[1].mean_max_depth_m.expect("mean"), g.points[2].mean_max_depth_m.expect("mean"));
    assert_close("two-point exponent", fit.exponent, (m20 / m10).ln() / 2f64.ln(), 1e-12);

    // One seed: points without spread have no CI (not a CI of zero).
    let one: Vec<&RunStats> = runs.iter().filter(|r| r.seed == SEEDS[0]).collect();
    let g = group_stats("g", &one, &FitOptions::default());
    assert!(g.points.iter().all(|p| p.runs == 1 && p.std_max_depth_m.is_none() && p.ci95_half_width_max_depth_m.is_none()));
    assert_eq!(g.fit.expect("fit").exponent_ci95, None);
}

// ---------------------------------------------------------------------------------------
// 4. Energy partition, balance and overlap.

/// Energy samples with known fractions of the launch energy L: at the start the projectile
/// carries L and the settled bed holds 0.002 L elastically; the ledger already shows 0.1 L
/// and 0.03 L dissipated (as in a file that starts after the pour); by the end the dashpots
/// have taken 0.6 L more, friction 0.25 L, and the bed keeps 0.05 L kinetic, 0.01 L
/// rotational and 0.004 L elastic besides the projectile's own kinetic energy.
fn energy_fixture(threshold: f64) -> (Fixture, f64) {
    let mut scene = Scene::new(V0, 3);
    scene.overlap_threshold = threshold;
    let (mut fixture, _) = poncelet_fixture(scene.clone(), 1e-5, &mut |_| 1.0);
    let l = scene.launch_energy_j();
    let t_end = fixture.projectile.last().expect("samples").t;
    let projectile_end = 0.5 * mass_kg() * REBOUND_M_PER_S * REBOUND_M_PER_S;
    let overlaps = [0.01, 0.03, 0.071, 0.02, 0.005];
    fixture.energy = overlaps
        .iter()
        .enumerate()
        .map(|(k, overlap)| {
            let f = k as f64 / (overlaps.len() - 1) as f64;
            EnergyValues {
                t: f * t_end,
                kinetic: (1.0 - f) * l + f * (projectile_end + 0.05 * l),
                rotational: f * 0.01 * l,
                elastic: 0.002 * l + f * 0.002 * l,
                normal: 0.1 * l + f * 0.6 * l,
                friction: 0.03 * l + f * 0.25 * l,
                // 1e-7 L at the start, −(2e-4 + 1e-7) L at the end.
                balance: (1e-7 - f * (2e-4 + 2e-7)) * l,
                overlap: *overlap,
            }
        })
        .collect();
    (fixture, l)
}

#[test]
fn energy_partition_balance_and_overlap() {
    let (fixture, l) = energy_fixture(0.05);
    let e = (fixture.energy.first().copied().expect("e0"), fixture.energy.last().copied().expect("e1"));
    assert_close("end balance", e.1.balance, (-2e-4 - 1e-7) * l, 1e-9);
    let s = fixture.analyse();
    assert_close("normal damping", s.energy_to_normal_damping, 0.6, 1e-12);
    assert_close("friction", s.energy_to_friction, 0.25, 1e-12);
    // |(−2e-4 − 1e-7) L − 1e-7 L| / L.
    assert_close("balance error", s.energy_balance_error, 2.002e-4, 1e-9);
    // 0.05 + 0.01 + (0.004 − 0.002).
    assert_close("left in bed", s.energy_left_in_bed, 0.062, 1e-9);
    assert_eq!(s.max_overlap_ratio, 0.071);
    assert!(s.overlap_beyond_validity);

    // The flag is strict: at or above the largest ratio it stays down.
    for (threshold, beyond) in [(0.0709, true), (0.071, false), (0.0711, false), (0.5, false)] {
        let s = energy_fixture(threshold).0.analyse();
        assert_eq!(s.max_overlap_ratio, 0.071);
        assert_eq!(s.overlap_beyond_validity, beyond, "threshold {threshold}");
    }
}

// ---------------------------------------------------------------------------------------
// 5. Crater width.

#[test]
fn crater_width_is_the_dip_around_the_impact_point() {
    // Impact at x = 10.3 mm: column 10. Columns 8–12 sink by 2 d (3 d at the centre): the
    // crater, k = 5 columns. Column 7 sinks by 0.3 d (below the ½ d threshold) and column 13
    // not at all; columns 15–16 sink by 2 d but are not connected to the impact point.
    let lowered = |c: usize| match c {
        10 => 3.0 * GRAIN_D_M,
        8..=12 | 15 | 16 => 2.0 * GRAIN_D_M,
        7 => 0.3 * GRAIN_D_M,
        _ => 0.0,
    };
    let (mut fixture, _) = poncelet_fixture(Scene::new(V0, 5), 1e-5, &mut |_| 1.0);
    let t_end = fixture.projectile.last().expect("samples").t;
    // Frames in between do not count: only the first and the last.
    let mut f = frames(t_end, &lowered);
    f.insert(1, bed_frame(0.5 * t_end, &|_| 10.0 * GRAIN_D_M, SURFACE_M));
    fixture.frames = f;
    let s = fixture.analyse();
    // The edges are found by bisection to a millionth of a grain diameter.
    assert_close("crater width", s.crater_width_m, 5.0 * GRAIN_D_M, 1e-5);

    // A column emptied entirely counts as sunk: widen the crater by one on the left. (Its
    // discs are moved out of the box rather than removed: frames keep their disc count.)
    let (mut fixture, _) = poncelet_fixture(Scene::new(V0, 5), 1e-5, &mut |_| 1.0);
    let mut f = frames(t_end, &lowered);
    let projectile = f[1].x.len() - 1;
    for x in &mut f[1].x[..projectile] {
        if (f64::from(*x) / GRAIN_D_M).floor() == 7.0 {
            *x = (BOX_WIDTH_M + 0.01) as f32;
        }
    }
    fixture.frames = f;
    assert_close("crater width", fixture.analyse().crater_width_m, 6.0 * GRAIN_D_M, 1e-5);

    // An untouched bed has no crater.
    let (fixture, _) = poncelet_fixture(Scene::new(V0, 5), 1e-5, &mut |_| 1.0);
    assert_eq!(fixture.analyse().crater_width_m, 0.0);
}

#[test]
fn depths_from_the_highest_top_surface_move_by_the_difference_of_the_surfaces() {
    // On the first frame, column 12 (2.2 mm from the impact point) stands 1.5 d above the flat
    // surface and column 3 (6.8 mm away, outside ±5 mm) 4 d: the highest top within ±5 mm is
    // column 12's.
    let (mut fixture, _) = poncelet_fixture(Scene::new(V0, 1), DT, &mut |_| 1.0);
    let raised = |c: usize| match c {
        12 => -1.5 * GRAIN_D_M,
        3 => -4.0 * GRAIN_D_M,
        _ => 0.0,
    };
    fixture.frames[0] = bed_frame(0.0, &raised, SURFACE_M + 3.0 * PROJECTILE_RADIUS_M);
    let top_of_column_12 = {
        let f = &fixture.frames[0];
        let k = 12 * LAYERS + LAYERS - 1;
        f64::from(f.y[k]) + f64::from(f.r[k])
    };
    let file = fixture.write();
    let rec = Recording::open(&file.0).expect("open");
    let recorded = analyse_in_full_with(&rec, SurfaceDefinition::ColumnMean, None).expect("analyse").stats;
    let highest = analyse_in_full_with(&rec, SurfaceDefinition::HighestTop, None).expect("analyse").stats;
    assert_eq!(recorded, analyse(&rec).expect("analyse"), "column-mean is the default");
    assert_eq!(recorded.surface_height_m, SURFACE_M, "the recording's surface");
    assert_eq!(highest.surface_height_m, top_of_column_12);
    let shift = top_of_column_12 - SURFACE_M;
    assert!((shift - 1.5 * GRAIN_D_M).abs() < 1e-6, "shift {shift}");
    assert_eq!(highest.max_depth_m, recorded.max_depth_m + shift);
    assert_eq!(highest.final_depth_m, recorded.final_depth_m + shift);
    // Nothing else of the run depends on where the surface is.
    assert_eq!(highest.time_of_max_depth_s, recorded.time_of_max_depth_s);
    assert_eq!(highest.drag, recorded.drag);
    assert_eq!(highest.stop_reason, recorded.stop_reason);
}

// ---------------------------------------------------------------------------------------
// 5. Experiments are not mixed.

/// `plunge-stats` groups runs whose scenes differ in the speed and the seed, and refuses runs
/// whose scenes differ in anything else, naming the key, unless `--allow-mixed`.
#[test]
fn runs_of_another_scene_are_refused_unless_allowed() {
    let file = |speed: f64, seed: u64, threshold: f64| {
        // With the outcome record a finished run carries (plunge-stats leaves out runs without).
        let scene = Scene { overlap_threshold: threshold, outcome: Some("arrested"), ..Scene::new(speed, seed) };
        poncelet_fixture(scene, DT, &mut |_| 1.0).0.write()
    };
    let (a, b, other) = (file(V0, 1, 0.05), file(2.0 * V0, 2, 0.05), file(V0, 3, 0.2));
    let stats = |files: &[&TempFile], extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_plunge-stats"))
            .args(files.iter().map(|f| &f.0))
            .args(extra)
            .output()
            .expect("run plunge-stats")
    };
    let same = stats(&[&a, &b], &[]);
    assert!(same.status.success(), "{}", String::from_utf8_lossy(&same.stderr));
    let mixed = stats(&[&a, &b, &other], &[]);
    let stderr = String::from_utf8_lossy(&mixed.stderr);
    assert_eq!(mixed.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("scene.stop.overlap_warning_ratio (0.05 vs 0.2)") && stderr.contains("--allow-mixed"), "{stderr}");
    assert!(mixed.stdout.is_empty(), "nothing is reported from a refused mix");
    let allowed = stats(&[&a, &b, &other], &["--allow-mixed"]);
    assert!(allowed.status.success(), "{}", String::from_utf8_lossy(&allowed.stderr));
    // Grouped by the differing key, the groups are two experiments side by side.
    let grouped = stats(&[&a, &b, &other], &["--group-by", "scene.stop.overlap_warning_ratio"]);
    assert!(grouped.status.success(), "{}", String::from_utf8_lossy(&grouped.stderr));
}

// ---------------------------------------------------------------------------------------
// 6. Figures.

/// `--plot DIR` writes Figures 2 and 3 as SVG by default and as PNG with `--format png`, the
/// groups named with their unit (`D = 4 mm`), the points' meaning in a caption line;
/// `--run-plots DIR` one four-panel figure per run.
#[test]
fn figures_are_written_as_svg_or_png_with_units_in_the_labels() {
    let files: Vec<TempFile> = [(V0, 1), (2.0 * V0, 1), (V0, 2), (2.0 * V0, 2)]
        .iter()
        .map(|&(speed, seed)| poncelet_fixture(Scene { outcome: Some("arrested"), ..Scene::new(speed, seed) }, DT, &mut |_| 1.0).0.write())
        .collect();
    let dir = unique_path();
    let plot = |extra: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_plunge-stats"))
            .args(files.iter().map(|f| &f.0))
            .arg("--plot")
            .arg(&dir)
            .args(extra)
            .output()
            .expect("run plunge-stats");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    plot(&[]);
    let diameter_mm = 2.0 * PROJECTILE_RADIUS_M * 1e3;
    for name in ["fig2-depth-vs-speed.svg", "fig3-depth-vs-speed-loglog.svg"] {
        let svg = std::fs::read_to_string(dir.join(name)).expect(name);
        assert!(svg.contains(&format!("D = {diameter_mm} mm")), "{name}: the group with its unit");
        assert!(svg.contains("95 % CI of the mean") && svg.contains("impact speed v₀ (m/s)"), "{name}");
        assert!(svg.contains("b = "), "{name}: the fitted exponent in the legend");
    }
    plot(&["--format", "png"]);
    for name in ["fig2-depth-vs-speed.png", "fig3-depth-vs-speed-loglog.png"] {
        let png = image::open(dir.join(name)).expect(name).to_rgb8();
        assert_eq!(png.dimensions(), (1150, 700), "{name}");
        assert!(png.pixels().any(|p| p.0 != [255, 255, 255]), "{name}: something is drawn");
    }
    // One figure per run, named after its recording.
    let runs_dir = dir.join("runs");
    plot(&["--run-plots", runs_dir.to_str().expect("utf-8 path")]);
    for f in &files {
        let stem = f.0.file_stem().expect("stem").to_string_lossy().into_owned();
        let svg = std::fs::read_to_string(runs_dir.join(format!("{stem}.svg"))).expect("the run's figure");
        for text in ["depth (mm)", "v_y (m/s)", "(eq. 1)", "αv² + βv + γ", "energy partition", "dissipated: normal damping"] {
            assert!(svg.contains(text), "{stem}: {text}");
        }
    }
    let refused = std::process::Command::new(env!("CARGO_BIN_EXE_plunge-stats"))
        .args(files.iter().map(|f| &f.0))
        .args(["--format", "pdf", "--plot"])
        .arg(&dir)
        .output()
        .expect("run plunge-stats");
    assert_ne!(refused.status.code(), Some(0), "an unknown format is refused");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_run_of_a_bed_counts_in_the_bootstrap_and_mostly_unarrested_speeds_are_not_fitted() {
    // A second run on every bed (as --allow-mixed lets in: the same beds under another scene)
    // that is deeper at 40 m/s only: the means use both runs, and so must every resample. With
    // the first run of each bed alone the bootstrap saw the exact law and a zero-width CI
    // around 0.5, while the point estimate moved.
    let runs = power_law_runs(0.0);
    let mut both = runs.clone();
    both.extend(runs.iter().map(|r| {
        let mut r = r.clone();
        if r.impact_speed_m_per_s == 40.0 {
            r.max_depth_m *= 1.0 + 0.02 * (r.seed - 10) as f64;
        }
        r
    }));
    let refs: Vec<&RunStats> = both.iter().collect();
    let fit = group_stats("mixed", &refs, &FitOptions::default()).fit.expect("fit");
    let Interval { low: lo, high: hi } = fit.exponent_ci95.expect("CI");
    assert!(fit.exponent > EXPONENT + 0.01, "b = {}", fit.exponent);
    assert!(lo <= fit.exponent && fit.exponent <= hi && hi - lo > 1e-3, "b = {} outside or at a point CI [{lo}, {hi}]", fit.exponent);

    // At 5 m/s three of the five runs hit the time cap: the cell's mean is a lower bound, shown
    // but not fitted.
    let mut capped = runs;
    for r in capped.iter_mut().filter(|r| r.impact_speed_m_per_s == 5.0 && r.seed <= 13) {
        r.stop_reason = StopReason::NotArrested;
    }
    let refs: Vec<&RunStats> = capped.iter().collect();
    let g = group_stats("capped", &refs, &FitOptions::default());
    let p5 = &g.points[0];
    assert_eq!((p5.impact_speed_m_per_s, p5.runs, p5.not_arrested, p5.mean_is_lower_bound, p5.in_fit), (5.0, 5, 3, true, false));
    assert_eq!(g.fit.expect("fit").points, 3);
    // Averaged in on request, it is fitted again.
    let g = group_stats("capped", &refs, &FitOptions { include_not_arrested: true, ..FitOptions::default() });
    assert!(g.points[0].in_fit && g.fit.expect("fit").points == 4);
}

// ---------------------------------------------------------------------------------------
// 7. Experiments compared.

/// `--compare`: two experiments on the same five bed seeds, B's bed–bed contacts four times
/// stiffer (its damping moved with them), B's depths following b = 0.6 where A's follow 0.5,
/// and each bed's deviation at a speed the same in both (a bed deep in A is deep in B). Paired
/// by seed, every resample's two means differ by the same factors, so the difference of
/// exponents is 0.1 in every resample; drawn independently (B's seeds relabelled), the
/// interval has the beds' spread.
#[test]
fn compare_shows_experiments_side_by_side_with_the_difference_of_their_exponents() {
    const SOFT: [(&str, &str); 2] = [("contact.bed_bed.normal_stiffness_n_per_m", "1241.9460000000001"), ("contact.bed_bed.normal_damping_n_s_per_m", "0.0211")];
    const STIFF: [(&str, &str); 2] = [("contact.bed_bed.normal_stiffness_n_per_m", "4967.784"), ("contact.bed_bed.normal_damping_n_s_per_m", "0.0421")];
    let mut rng = SplitMix64(0xC0FFEE);
    let mut soft = Vec::new();
    let mut stiff = Vec::new();
    let mut relabelled = Vec::new();
    for seed in SEEDS {
        for v in SPEEDS {
            let deviation = 1.0 + 0.05 * rng.symmetric();
            let file = |exponent: f64, keys: &[(&'static str, &'static str)], seed: u64| {
                let scene = Scene { outcome: Some("arrested"), extra: keys.to_vec(), ..Scene::new(v, seed) };
                descent_fixture(scene, PREFACTOR * v.powf(exponent) * deviation).write()
            };
            soft.push(file(0.5, &SOFT, seed));
            stiff.push(file(0.6, &STIFF, seed));
            relabelled.push(file(0.6, &STIFF, seed + 100));
        }
    }
    let stats = |sets: &[&[TempFile]], extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_plunge-stats"))
            .args(sets.iter().flat_map(|set| set.iter().map(|f| &f.0)))
            .args(extra)
            .output()
            .expect("run plunge-stats")
    };
    // Without --compare they are refused as a mix; by the stiffness alone too (the damping moved).
    let mixed = stats(&[&soft, &stiff], &[]);
    assert_eq!(mixed.status.code(), Some(1), "{}", String::from_utf8_lossy(&mixed.stderr));
    let by_stiffness = stats(&[&soft, &stiff], &["--group-by", "scene.contact.bed_bed.normal_stiffness_n_per_m"]);
    let stderr = String::from_utf8_lossy(&by_stiffness.stderr);
    assert!(by_stiffness.status.code() == Some(1) && stderr.contains("scene.contact.bed_bed.normal_damping_n_s_per_m"), "{stderr}");
    // --compare names what differs, fits each and pairs the beds.
    let json = |sets: &[&[TempFile]]| {
        let out = stats(sets, &["--compare", "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).expect("json")
    };
    let report = json(&[&soft, &stiff]);
    assert_eq!(report["layout"], "plunge-stats/3");
    assert_eq!(report["group_by"], "experiment");
    let experiments = report["experiments"].as_array().expect("experiments");
    assert_eq!(experiments.len(), 2);
    assert_eq!((experiments[0]["name"].as_str(), experiments[1]["name"].as_str()), (Some("A"), Some("B")));
    for (e, keys) in experiments.iter().zip([SOFT, STIFF]) {
        let differs: BTreeMap<String, String> = serde_json::from_value(e["differs_in"].clone()).expect("differs_in");
        assert_eq!(differs, keys.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect::<BTreeMap<_, _>>());
        assert_eq!(e["runs"].as_array().expect("runs").len(), SEEDS.len() * SPEEDS.len());
    }
    let exponent = |k: usize| report["groups"][k]["fit"]["exponent"].as_f64().expect("exponent");
    assert!((exponent(0) - 0.5).abs() < 0.02 && (exponent(1) - 0.6).abs() < 0.02, "b = {} and {}", exponent(0), exponent(1));
    let difference = &report["exponent_differences"][0];
    assert_eq!((difference["experiment"].as_str(), difference["baseline"].as_str()), (Some("B"), Some("A")));
    assert_eq!(difference["resampling"], "paired_by_seed");
    assert!((difference["difference"].as_f64().expect("difference") - (exponent(1) - exponent(0))).abs() < 1e-12);
    let ci = |d: &serde_json::Value| (d["ci95"]["low"].as_f64().expect("low"), d["ci95"]["high"].as_f64().expect("high"));
    let (low, high) = ci(difference);
    assert!((low - 0.1).abs() < 1e-9 && (high - 0.1).abs() < 1e-9, "paired: every resample's difference is 0.1, CI [{low}, {high}]");
    let independent = json(&[&soft, &relabelled]);
    let difference = &independent["exponent_differences"][0];
    assert_eq!(difference["resampling"], "independent");
    let (low, high) = ci(difference);
    assert!(low < 0.1 && 0.1 < high && high - low > 0.01, "independent: the beds' spread, CI [{low}, {high}]");
    // The readable report says which experiment is which and what the difference is.
    let table = stats(&[&soft, &stiff], &["--compare"]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("B      20 runs  contact.bed_bed.normal_damping_n_s_per_m = 0.0421, contact.bed_bed.normal_stiffness_n_per_m = 4967.78"), "{text}");
    assert!(text.contains("experiment = B") && text.contains("b(B) − b(A) = +0.1000, 95 % CI [+0.1000, +0.1000] (paired by bed seed, 5 beds)"), "{text}");
    // Figures: one series per experiment, named by what differs.
    let dir = unique_path();
    let plotted = stats(&[&soft, &stiff], &["--compare", "--plot", dir.to_str().expect("utf-8 path")]);
    assert!(plotted.status.success(), "{}", String::from_utf8_lossy(&plotted.stderr));
    let svg = std::fs::read_to_string(dir.join("fig3-depth-vs-speed-loglog.svg")).expect("figure 3");
    assert!(svg.contains("bed_bed.normal_stiffness_n_per_m = 4967.78") && svg.contains("bed_bed.normal_stiffness_n_per_m = 1241.95") && svg.contains("A (baseline)"), "legend");
    std::fs::remove_dir_all(&dir).ok();
    // --compare decides the groups: with --group-by or --allow-mixed it is a usage error.
    for other in [&["--group-by", "seed"][..], &["--allow-mixed"]] {
        let refused = stats(&[&soft], &[&["--compare"][..], other].concat());
        assert_eq!(refused.status.code(), Some(2), "{other:?}: {}", String::from_utf8_lossy(&refused.stderr));
    }
}
