//! Reading checkpoints back from a recording, for beds and bit-for-bit restarts.

use std::path::Path;

use glam::DVec2;
use plunge_schemas::{plunge as pb, topics};

use plunge_format::recording::Recording;

use super::capture::{CheckpointData, RecordHeader};
use super::metadata::{OUTCOME, SETTLED, SETTLED_STEP, STOP_REASON};
use super::error::RecordError;
use crate::physics::{DiscSpec, EnergyLedger, Particles};
use crate::run::monitors::{ImpactMonitors, SinceLaunch};
use plunge_format::descent::DescentState;

/// The checkpoint at `step` (or the last one) of the recording at `path`. Only the chunks
/// holding `/checkpoint` are decompressed (through plunge-tools' reader), not the frames.
pub fn read_checkpoint(path: &Path, step: Option<u64>) -> Result<CheckpointData, RecordError> {
    checkpoint_of(&Recording::open(path)?, step)
}

/// The bed of a bed recording from `plunge prepare`: its last checkpoint, which must be the
/// settled state that the recording's outcome names. A file that was not finished (cut short,
/// or its `prepare` killed), whose preparation stopped before the bed settled, or whose last
/// checkpoint is not the settled one (sliced, recovered) is refused with that reason.
pub fn read_bed(path: &Path) -> Result<CheckpointData, RecordError> {
    // Opened even if unfinished, to say why it is no bed.
    let recording = Recording::open_with(path, true)?;
    let refuse = |reason: String| RecordError::Missing { path: path.display().to_string(), reason: format!("not a settled bed: {reason}") };
    if !recording.is_finished() {
        return Err(refuse("the file was not finished (no summary): cut short, or its `plunge prepare` was killed; prepare the bed again".into()));
    }
    let metadata = recording.metadata()?;
    if metadata.contains_key(plunge_schemas::metadata::SLICE) {
        return Err(refuse("it is a slice of a recording (plunge-slice), not the recording `plunge prepare` wrote; give the original bed".into()));
    }
    let outcome = metadata.get(OUTCOME);
    let settled_step = match outcome.and_then(|o| o.get(STOP_REASON)).map(String::as_str) {
        Some(SETTLED) => outcome.and_then(|o| o.get(SETTLED_STEP)).and_then(|s| s.parse::<u64>().ok()),
        Some(other) => return Err(refuse(format!("its preparation ended with `{other}` before the bed settled"))),
        None => None,
    };
    let settled_step = settled_step.ok_or_else(|| {
        refuse(format!("no `{OUTCOME}.{STOP_REASON} = {SETTLED}` record with its `{SETTLED_STEP}` (not a recording of `plunge prepare`, or one that failed)"))
    })?;
    let bed = checkpoint_of(&recording, None)?;
    if bed.header.step != settled_step {
        return Err(refuse(format!(
            "its last /checkpoint is at step {}, the settled bed at step {settled_step} (a slice or a recovered file?)",
            bed.header.step
        )));
    }
    if bed.particles.projectile().is_some() {
        return Err(refuse("its last checkpoint has a projectile; give a bed from `plunge prepare`".into()));
    }
    Ok(bed)
}

/// The scene a bed recording was prepared with, as its flattened `scene` metadata
/// (`bed.radius_m`, `box.width_m`, `seed`, …).
pub fn bed_scene(path: &Path) -> Result<std::collections::BTreeMap<String, String>, RecordError> {
    let recording = Recording::open_with(path, true)?;
    Ok(recording.metadata_so_far().get(plunge_schemas::metadata::SCENE).cloned().unwrap_or_default())
}

/// The (step, time (s)) of every `/checkpoint` of `recording`, in order, without decoding their
/// states (an unfinished file: those before the damage).
pub fn checkpoint_headers(recording: &Recording) -> Result<Vec<RecordHeader>, RecordError> {
    let name = recording.path().to_string();
    let (messages, damage) = recording.messages_before_damage(&[topics::CHECKPOINT])?;
    if let Some(damage) = damage.filter(|_| recording.is_finished()) {
        return Err(damage.into());
    }
    messages
        .iter()
        .map(|message| {
            pb::root_as_checkpoint(&message.data)
                .map(|c| RecordHeader { step: c.step(), time_s: c.time_s() })
                .map_err(|e| RecordError::Decode { path: name.clone(), topic: topics::CHECKPOINT.into(), sequence: message.sequence, reason: e.to_string() })
        })
        .collect()
}

/// The checkpoint at `step` (or the last one) of `recording`.
pub fn checkpoint_of(recording: &Recording, step: Option<u64>) -> Result<CheckpointData, RecordError> {
    let name = recording.path().to_string();
    let mut found = None;
    // An unfinished file (opened as such) gives its checkpoints before the damage.
    let (messages, damage) = recording.messages_before_damage(&[topics::CHECKPOINT])?;
    if let Some(damage) = damage.filter(|_| recording.is_finished()) {
        return Err(damage.into());
    }
    for message in messages {
        let decode_error = |reason: String| RecordError::Decode {
            path: name.clone(),
            topic: topics::CHECKPOINT.into(),
            sequence: message.sequence,
            reason,
        };
        let c = pb::root_as_checkpoint(&message.data).map_err(|e| decode_error(e.to_string()))?;
        if step.is_none_or(|s| s == c.step()) {
            found = Some(decode(&c).map_err(decode_error)?);
            if step.is_some() {
                break;
            }
        }
    }
    found.ok_or_else(|| RecordError::Missing {
        path: name,
        reason: match step {
            Some(s) => format!("no /checkpoint at step {s}"),
            None => "no /checkpoint message".into(),
        },
    })
}

fn decode(c: &pb::Checkpoint<'_>) -> Result<CheckpointData, String> {
    let column = |v: Option<flatbuffers::Vector<'_, f64>>, name: &str| -> Result<Vec<f64>, String> {
        v.map(|v| v.iter().collect()).ok_or_else(|| format!("field {name} missing"))
    };
    let x = column(c.x_m(), "x_m")?;
    let n = x.len();
    let fields = [
        ("y_m", column(c.y_m(), "y_m")?),
        ("vx_m_per_s", column(c.vx_m_per_s(), "vx_m_per_s")?),
        ("vy_m_per_s", column(c.vy_m_per_s(), "vy_m_per_s")?),
        ("angle_rad", column(c.angle_rad(), "angle_rad")?),
        ("omega_rad_per_s", column(c.omega_rad_per_s(), "omega_rad_per_s")?),
        ("radius_m", column(c.radius_m(), "radius_m")?),
        ("mass_kg", column(c.mass_kg(), "mass_kg")?),
        ("force_x_n", column(c.force_x_n(), "force_x_n")?),
        ("force_y_n", column(c.force_y_n(), "force_y_n")?),
        ("torque_n_m", column(c.torque_n_m(), "torque_n_m")?),
    ];
    if let Some((name, v)) = fields.iter().find(|(_, v)| v.len() != n) {
        return Err(format!("field {name} has {} values, x_m has {n}", v.len()));
    }
    let [y, vx, vy, angle, omega, radius, mass, fx, fy, torque] = fields.map(|f| f.1);
    let discs: Vec<DiscSpec> = (0..n)
        .map(|i| DiscSpec {
            position_m: DVec2::new(x[i], y[i]),
            velocity_m_per_s: DVec2::new(vx[i], vy[i]),
            angle_rad: angle[i],
            omega_rad_per_s: omega[i],
            radius_m: radius[i],
            mass_kg: mass[i],
        })
        .collect();
    let projectile = match c.projectile_index() {
        -1 => None,
        i if i >= 0 && i as usize + 1 == n => Some(i as usize),
        i => return Err(format!("projectile_index {i} is not the last of {n} discs")),
    };
    let mut particles = match projectile {
        Some(p) => Particles::new(&discs[..p], Some(discs[p])),
        None => Particles::new(&discs, None),
    };
    particles.contact_force_n = fx.iter().zip(&fy).map(|(x, y)| DVec2::new(*x, *y)).collect();
    particles.contact_torque_n_m = torque;
    let calm_steps: Vec<u32> = c.calm_steps().map(|v| v.iter().collect()).unwrap_or_default();
    if let Some(asleep) = c.asleep() {
        if asleep.len() != n || calm_steps.len() != n {
            return Err(format!("fields asleep and calm_steps have {} and {} values, x_m has {n}", asleep.len(), calm_steps.len()));
        }
        particles.asleep = asleep.iter().collect();
    }
    let springs = c.springs().map(|s| s.iter().map(|s| (s.first(), s.second(), s.spring_m())).collect()).unwrap_or_default();
    Ok(CheckpointData {
        header: RecordHeader { step: c.step(), time_s: c.time_s() },
        dt_s: c.dt_s(),
        particles,
        springs,
        open_contacts: c
            .open_contacts()
            .map(|o| o.iter().map(|o| (o.first(), o.second(), o.peak_normal_force_n())).collect())
            .unwrap_or_default(),
        ledger: EnergyLedger {
            kinetic_j: c.kinetic_j(),
            rotational_j: c.rotational_j(),
            gravitational_j: c.gravitational_j(),
            elastic_j: c.elastic_j(),
            dissipated_normal_j: c.dissipated_normal_j(),
            dissipated_friction_j: c.dissipated_friction_j(),
            slept_j: c.slept_j(),
            lever_arm_work_j: c.lever_arm_work_j(),
            // Checkpoints written before the booked works: a continuation books from zero.
            contact_work_j: c.contact_work_j().unwrap_or(0.0),
            gravity_work_j: c.gravity_work_j().unwrap_or(0.0),
            half_kick_j: c.half_kick_j().unwrap_or(0.0),
        },
        calm_steps,
        impact: c.impact().map(|m| ImpactMonitors {
            descent: DescentState {
                first_contact_s: m.first_contact_s(),
                arrest_since_s: m.arrest_since_s(),
                over: m.descent_over(),
                max_depth_m: m.max_depth_m(),
                time_of_max_depth_s: m.time_of_max_depth_s(),
                rest_since_s: m.rest_since_s(),
                // A checkpoint of before stop rules other than the first descent's: the two maxima agree.
                first_descent_max_depth_m: m.first_descent_max_depth_m().unwrap_or(m.max_depth_m()),
                time_of_first_descent_max_depth_s: m.time_of_first_descent_max_depth_s().unwrap_or(m.time_of_max_depth_s()),
            },
            since_launch: SinceLaunch {
                peak_deceleration_m_per_s2: m.peak_deceleration_m_per_s2(),
                max_overlap_ratio: m.max_overlap_ratio(),
                launch_total_energy_j: m.launch_total_energy_j(),
                asleep_disc_steps: m.asleep_disc_steps(),
            },
        }),
    })
}
