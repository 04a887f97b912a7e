//! From a scene file to a [`Scene`]: overlay the file on its preset, then check every field
//! and derive the quantities the simulator needs.

use glam::DVec2;

use super::derived::PairDerived;
use super::error::{invalid, SceneError};
use super::file::{LawFile, SceneFile, WallName};
use super::preset::{preset, PRESET_NAMES};
use super::{BedSpec, BoxSpec, ContactSpec, DerivedPairs, ProjectileSpec, Scene, SettleSpec, SleepSpec, StepChoice, StopSpec, TimeStep};
use crate::bed::Protocol;
use crate::physics::{ContactLaw, ContactOptions, PairLaws};

/// Densest random packing fraction of mono-sized discs, used to check that a bed fits.
const RANDOM_CLOSE_PACKING_2D: f64 = 0.82;

pub(super) fn validate(file: SceneFile) -> Result<Scene, SceneError> {
    let name = file.preset.clone().unwrap_or_else(|| "paper".to_string());
    let base = preset(&name)
        .ok_or_else(|| SceneError::UnknownPreset { name: name.clone(), known: PRESET_NAMES.join(", ") })?;
    build(name, overlay(base, file)?)
}

/// The file's fields over the preset's. A file that sets either `time.dt_s` or
/// `time.steps_per_contact` replaces both, so it can switch between a given and an auto step.
fn overlay(base: SceneFile, file: SceneFile) -> Result<SceneFile, SceneError> {
    let internal = |e: &dyn std::fmt::Display| SceneError::Parse { path: "(overlay on preset)".into(), message: e.to_string() };
    let mut base_value = toml::Value::try_from(&base).map_err(|e| internal(&e))?;
    let file_value = toml::Value::try_from(&file).map_err(|e| internal(&e))?;
    if let Some(time) = file.time.as_ref() {
        if time.dt_s.is_some() || time.steps_per_contact.is_some() {
            if let Some(t) = base_value.get_mut("time").and_then(|t| t.as_table_mut()) {
                t.remove("dt_s");
                t.remove("steps_per_contact");
            }
        }
    }
    merge(&mut base_value, file_value);
    base_value.try_into().map_err(|e| internal(&e))
}

fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// Takes a field that the preset always sets.
fn need<T>(value: Option<T>, field: &str) -> Result<T, SceneError> {
    value.ok_or_else(|| invalid(field, "missing (the preset does not set it either)"))
}

/// Widest box accepted, in smallest bed diameters: frames record positions as f32 (a relative
/// resolution of 6e-8), so at 10⁶ diameters a position resolves 0.06 of a diameter.
const MAX_WIDTH_IN_DIAMETERS: f64 = 1e6;

fn positive(value: f64, field: &str) -> Result<f64, SceneError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(invalid(field, format!("must be a finite number > 0 (got {value})")))
    }
}

fn non_negative(value: f64, field: &str) -> Result<f64, SceneError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(invalid(field, format!("must be a finite number ≥ 0 (got {value})")))
    }
}

fn law(file: &LawFile, section: &str) -> Result<ContactLaw, SceneError> {
    let f = |name: &str| format!("{section}.{name}");
    Ok(ContactLaw {
        normal_stiffness_n_per_m: positive(
            need(file.normal_stiffness_n_per_m, &f("normal_stiffness_n_per_m"))?,
            &f("normal_stiffness_n_per_m"),
        )?,
        normal_damping_n_s_per_m: non_negative(
            need(file.normal_damping_n_s_per_m, &f("normal_damping_n_s_per_m"))?,
            &f("normal_damping_n_s_per_m"),
        )?,
        tangential_stiffness_n_per_m: non_negative(
            need(file.tangential_stiffness_n_per_m, &f("tangential_stiffness_n_per_m"))?,
            &f("tangential_stiffness_n_per_m"),
        )?,
        friction_coefficient: non_negative(
            need(file.friction_coefficient, &f("friction_coefficient"))?,
            &f("friction_coefficient"),
        )?,
    })
}

/// `law` with its stiffnesses × f and its normal damping × √f: the same damping ratio
/// c_n / (2√(k_n m)) and restitution, contact times × f^−½.
fn stiffened(law: ContactLaw, f: f64) -> ContactLaw {
    if f == 1.0 {
        return law;
    }
    ContactLaw {
        normal_stiffness_n_per_m: law.normal_stiffness_n_per_m * f,
        normal_damping_n_s_per_m: law.normal_damping_n_s_per_m * f.sqrt(),
        tangential_stiffness_n_per_m: law.tangential_stiffness_n_per_m * f,
        friction_coefficient: law.friction_coefficient,
    }
}

/// A disc mass that the contact laws can divide by: a normal (not subnormal, not zero) f64.
fn usable_mass(mass_kg: f64, field: &str) -> Result<f64, SceneError> {
    if mass_kg.is_normal() {
        Ok(mass_kg)
    } else {
        Err(invalid(field, format!("gives a disc mass of {mass_kg:e} kg, too small to compute with (below {:e} kg)", f64::MIN_POSITIVE)))
    }
}

/// Overdamped contacts (ζ ≥ 1) never rebound and have no contact time: refused.
fn underdamped(d: &PairDerived, section: &str) -> Result<(), SceneError> {
    if d.damping_ratio < 1.0 {
        Ok(())
    } else {
        Err(invalid(
            &format!("{section}.normal_damping_n_s_per_m"),
            format!("damping ratio ζ = {:.3} ≥ 1 (overdamped); use c_n < 2√(k_n m_eff)", d.damping_ratio),
        ))
    }
}

fn time_step(
    dt_s: Option<f64>,
    steps_per_contact: Option<f64>,
    allow_unstable: bool,
    derived: &DerivedPairs,
    section: &str,
) -> Result<TimeStep, SceneError> {
    let t_c = derived.shortest_contact_time_s();
    let limit = derived.stability_limit_s();
    let (dt_s, choice) = match (dt_s, steps_per_contact) {
        (Some(dt), _) => (positive(dt, &format!("{section}.dt_s"))?, StepChoice::Given),
        (None, Some(n)) => (t_c / positive(n, &format!("{section}.steps_per_contact"))?, StepChoice::Auto),
        (None, None) => return Err(invalid(&format!("{section}.dt_s"), "give dt_s or steps_per_contact")),
    };
    let unstable = dt_s > limit;
    if unstable && !allow_unstable {
        let field = match choice {
            StepChoice::Given => format!("{section}.dt_s"),
            StepChoice::Auto => format!("{section}.steps_per_contact"),
        };
        return Err(invalid(
            &field,
            format!(
                "dt = {dt_s:e} s is above the stability limit {limit:e} s (N = t_c/dt = {:.2}); \
                 lower it, or set time.allow_unstable_dt = true to force it",
                t_c / dt_s
            ),
        ));
    }
    Ok(TimeStep { dt_s, choice, steps_per_contact: t_c / dt_s, stability_limit_s: limit, unstable })
}

fn build(name: String, f: SceneFile) -> Result<Scene, SceneError> {
    let mut effective_file = f.clone();
    let bed = need(f.bed, "bed")?;
    let proj = need(f.projectile, "projectile")?;
    let container = need(f.container, "box")?;
    let model = need(f.model, "model")?;
    let contact = need(f.contact, "contact")?;
    let time = need(f.time, "time")?;
    let settle = need(f.settle, "settle")?;
    let stop = need(f.stop, "stop")?;
    let sleep = need(f.sleep, "sleep")?;

    let count = need(bed.count, "bed.count")?;
    if count < 1 {
        return Err(invalid("bed.count", format!("must be ≥ 1 (got {count})")));
    }
    let count = count as usize;
    let bed_radius = 0.5 * positive(need(bed.diameter_m, "bed.diameter_m")?, "bed.diameter_m")?;
    let bed_density = positive(need(bed.density_kg_per_m3, "bed.density_kg_per_m3")?, "bed.density_kg_per_m3")?;
    let spread = need(bed.diameter_spread, "bed.diameter_spread")?;
    if !(spread.is_finite() && (0.0..1.0).contains(&spread)) {
        return Err(invalid("bed.diameter_spread", format!("must be in [0, 1): diameters are uniform in [d(1 − s), d(1 + s)] (got {spread})")));
    }
    let (smallest_radius, largest_radius) = (bed_radius * (1.0 - spread), bed_radius * (1.0 + spread));
    let thickness = positive(model.thickness_m.unwrap_or(2.0 * bed_radius), "model.thickness_m")?;
    let disc_mass = |density: f64, radius: f64| density * std::f64::consts::PI * radius * radius * thickness;

    let width = positive(need(container.width_m, "box.width_m")?, "box.width_m")?;
    let height = positive(need(container.height_m, "box.height_m")?, "box.height_m")?;
    let mut walls = need(container.walls, "box.walls")?;
    walls.sort();
    walls.dedup();
    if !walls.contains(&WallName::Bottom) {
        return Err(invalid("box.walls", format!("{walls:?} has no \"bottom\": the bed settles on the floor")));
    }
    if width > MAX_WIDTH_IN_DIAMETERS * 2.0 * smallest_radius {
        return Err(invalid(
            "box.width_m",
            format!(
                "{width} m is more than {MAX_WIDTH_IN_DIAMETERS:e} of the smallest bed diameter {} m: recorded positions \
                 (f32) would not resolve a tenth of a disc",
                2.0 * smallest_radius
            ),
        ));
    }
    if 2.0 * largest_radius >= width {
        return Err(invalid("bed.diameter_m", format!("{} m (the largest bed diameter) does not fit in box.width_m = {width} m", 2.0 * largest_radius)));
    }
    let bed_area = count as f64 * std::f64::consts::PI * bed_radius * bed_radius;
    let settled_height = bed_area / (RANDOM_CLOSE_PACKING_2D * width);
    if settled_height > height {
        return Err(invalid(
            "bed.count",
            format!(
                "{count} discs fill {:.4} m of the box even at random close packing ({RANDOM_CLOSE_PACKING_2D}); \
                 box.height_m is {height} m",
                settled_height
            ),
        ));
    }

    let p_radius = 0.5 * positive(need(proj.diameter_m, "projectile.diameter_m")?, "projectile.diameter_m")?;
    if 2.0 * p_radius >= width {
        return Err(invalid(
            "projectile.diameter_m",
            format!("{} m is not narrower than box.width_m = {width} m", 2.0 * p_radius),
        ));
    }
    let p_density =
        positive(need(proj.density_kg_per_m3, "projectile.density_kg_per_m3")?, "projectile.density_kg_per_m3")?;
    let speed = positive(
        need(proj.impact_speed_m_per_s, "projectile.impact_speed_m_per_s")?,
        "projectile.impact_speed_m_per_s",
    )?;
    let impact_x = proj.impact_x_m.unwrap_or(0.5 * width);
    if !(impact_x.is_finite() && impact_x >= p_radius && impact_x <= width - p_radius) {
        return Err(invalid(
            "projectile.impact_x_m",
            format!("{impact_x} m puts the projectile outside the box [{p_radius}, {}] m", width - p_radius),
        ));
    }
    let angle = need(proj.impact_angle_rad, "projectile.impact_angle_rad")?;
    if !(angle.is_finite() && angle.abs() < std::f64::consts::FRAC_PI_2) {
        return Err(invalid("projectile.impact_angle_rad", format!("must be in (−π/2, π/2) (got {angle})")));
    }
    let gap = non_negative(need(proj.start_gap_m, "projectile.start_gap_m")?, "projectile.start_gap_m")?;

    let g = need(f.gravity.and_then(|g| g.acceleration_m_per_s2), "gravity.acceleration_m_per_s2")?;
    let g: [f64; 2] = g.as_slice().try_into().map_err(|_| {
        invalid("gravity.acceleration_m_per_s2", format!("must be a 2D vector [x, y] (got {} components: {g:?})", g.len()))
    })?;
    if !g.iter().all(|x| x.is_finite()) {
        return Err(invalid("gravity.acceleration_m_per_s2", format!("must be finite (got {g:?})")));
    }
    if g[1] >= 0.0 {
        return Err(invalid("gravity.acceleration_m_per_s2", format!("must point down, towards the floor (a negative y component; got {g:?})")));
    }

    let bed_bed = law(&need(contact.bed_bed, "contact.bed_bed")?, "contact.bed_bed")?;
    let wall = law(&need(contact.wall, "contact.wall")?, "contact.wall")?;
    let projectile_bed = match &proj.contact {
        Some(file) => {
            let defaults = |o: Option<f64>, d: f64| Some(o.unwrap_or(d));
            law(
                &LawFile {
                    normal_stiffness_n_per_m: defaults(file.normal_stiffness_n_per_m, bed_bed.normal_stiffness_n_per_m),
                    normal_damping_n_s_per_m: defaults(file.normal_damping_n_s_per_m, bed_bed.normal_damping_n_s_per_m),
                    tangential_stiffness_n_per_m: defaults(
                        file.tangential_stiffness_n_per_m,
                        bed_bed.tangential_stiffness_n_per_m,
                    ),
                    friction_coefficient: defaults(file.friction_coefficient, bed_bed.friction_coefficient),
                },
                "projectile.contact",
            )?
        }
        None => bed_bed,
    };
    let stiffness_factor = positive(need(contact.stiffness_factor, "contact.stiffness_factor")?, "contact.stiffness_factor")?;
    let [bed_bed, projectile_bed, wall] = [bed_bed, projectile_bed, wall].map(|l| stiffened(l, stiffness_factor));
    let options = ContactOptions {
        attractive_normal: need(model.attractive_normal, "model.attractive_normal")?,
        coulomb_limit: need(model.coulomb_limit, "model.coulomb_limit")?,
        lever_arm: need(model.lever_arm, "model.lever_arm")?,
    };

    // The effective file spells out the defaults derived from other fields.
    effective_file.preset = Some(name.clone());
    if let Some(p) = effective_file.projectile.as_mut() {
        p.impact_x_m = Some(impact_x);
    }
    if let Some(m) = effective_file.model.as_mut() {
        m.thickness_m = Some(thickness);
    }
    let bed_mass = usable_mass(disc_mass(bed_density, bed_radius), "bed.density_kg_per_m3")?;
    let p_mass = usable_mass(disc_mass(p_density, p_radius), "projectile.density_kg_per_m3")?;
    // The shortest contacts and the smallest critical steps are those of the smallest discs.
    let smallest_mass = usable_mass(disc_mass(bed_density, smallest_radius), "bed.diameter_spread")?;
    let bed_body = (smallest_mass, smallest_radius);
    let p_body = (p_mass, p_radius);
    let att = options.attractive_normal;
    let derived = DerivedPairs {
        bed_bed: PairDerived::new(&bed_bed, bed_body, Some(bed_body), att),
        projectile_bed: PairDerived::new(&projectile_bed, p_body, Some(bed_body), att),
        bed_wall: PairDerived::new(&wall, bed_body, None, att),
        projectile_wall: PairDerived::new(&wall, p_body, None, att),
    };
    underdamped(&derived.bed_bed, "contact.bed_bed")?;
    underdamped(&derived.projectile_bed, if proj.contact.is_some() { "projectile.contact" } else { "contact.bed_bed" })?;
    underdamped(&derived.bed_wall, "contact.wall")?;
    underdamped(&derived.projectile_wall, "contact.wall")?;

    let allow_unstable = time.allow_unstable_dt.unwrap_or(false);
    let step = time_step(time.dt_s, time.steps_per_contact, allow_unstable, &derived, "time")?;
    let settle_step = time_step(None, settle.steps_per_contact, allow_unstable, &derived, "settle")?;
    let skin = positive(need(time.skin_m, "time.skin_m")?, "time.skin_m")?;
    // A disc that moves more than its radius in one step is caught when the lists are
    // rebuilt, which a move of half the skin forces: so the skin must stay below a diameter.
    let smallest_radius = smallest_radius.min(p_radius);
    if skin >= 2.0 * smallest_radius {
        return Err(invalid("time.skin_m", format!("{skin} m is not below the smallest disc's diameter {} m", 2.0 * smallest_radius)));
    }

    let fraction = need(stop.arrest_velocity_fraction, "stop.arrest_velocity_fraction")?;
    if !(fraction.is_finite() && fraction > 0.0 && fraction < 1.0) {
        return Err(invalid("stop.arrest_velocity_fraction", format!("must be in (0, 1) (got {fraction})")));
    }
    let protocol = need(settle.protocol, "settle.protocol")?;
    let packing = need(settle.pour_packing_fraction, "settle.pour_packing_fraction")?;
    let jitter = need(settle.lattice_jitter, "settle.lattice_jitter")?;
    check_insertion(protocol, packing, jitter, largest_radius, width)?;
    let square_spacing = need(settle.square_lattice_spacing_m, "settle.square_lattice_spacing_m")?;
    let square_offset = need(settle.square_lattice_offset_m, "settle.square_lattice_offset_m")?;
    if protocol == Protocol::SquareLatticeDrop {
        check_square_lattice(square_spacing, square_offset, largest_radius, width)?;
    }
    let rms = non_negative(need(settle.initial_velocity_rms_m_per_s, "settle.initial_velocity_rms_m_per_s")?, "settle.initial_velocity_rms_m_per_s")?;
    if rms > 0.0 && count < 2 {
        return Err(invalid("settle.initial_velocity_rms_m_per_s", "needs at least two discs (their mean momentum is removed)"));
    }
    let preparation_friction = |given: Option<f64>, field: &str, contact: f64| given.map_or(Ok(contact), |mu| non_negative(mu, field));
    let prep_bed_bed_mu = preparation_friction(settle.bed_bed_friction_coefficient, "settle.bed_bed_friction_coefficient", bed_bed.friction_coefficient)?;
    let prep_wall_mu = preparation_friction(settle.wall_friction_coefficient, "settle.wall_friction_coefficient", wall.friction_coefficient)?;

    let scene = Scene {
        preset: name,
        seed: need(f.seed, "seed")?,
        bed: BedSpec { count, radius_m: bed_radius, density_kg_per_m3: bed_density, mass_kg: bed_mass, diameter_spread: spread },
        projectile: ProjectileSpec {
            radius_m: p_radius,
            density_kg_per_m3: p_density,
            mass_kg: p_mass,
            impact_speed_m_per_s: speed,
            impact_x_m: impact_x,
            impact_angle_rad: angle,
            start_gap_m: gap,
        },
        container: BoxSpec { width_m: width, height_m: height, walls },
        gravity_m_per_s2: DVec2::from_array(g),
        thickness_m: thickness,
        options,
        contact: ContactSpec { laws: PairLaws { bed_bed, projectile_bed, wall }, stiffness_factor },
        time: step,
        skin_m: skin,
        settle: SettleSpec {
            step: settle_step,
            kinetic_energy_per_disc_j: positive(
                need(settle.kinetic_energy_per_disc_j, "settle.kinetic_energy_per_disc_j")?,
                "settle.kinetic_energy_per_disc_j",
            )?,
            quiet_time_s: non_negative(need(settle.quiet_time_s, "settle.quiet_time_s")?, "settle.quiet_time_s")?,
            max_time_s: positive(need(settle.max_time_s, "settle.max_time_s")?, "settle.max_time_s")?,
            protocol,
            pour_packing_fraction: packing,
            lattice_jitter: jitter,
            square_lattice_spacing_m: square_spacing,
            square_lattice_offset_m: square_offset,
            initial_velocity_rms_m_per_s: rms,
            bed_bed_friction_coefficient: prep_bed_bed_mu,
            wall_friction_coefficient: prep_wall_mu,
        },
        stop: StopSpec {
            time_cap_s: positive(need(stop.time_cap_s, "stop.time_cap_s")?, "stop.time_cap_s")?,
            arrest_velocity_fraction: fraction,
            arrest_window_s: non_negative(need(stop.arrest_window_s, "stop.arrest_window_s")?, "stop.arrest_window_s")?,
            rule: need(stop.rule, "stop.rule")?,
            rest_speed_m_per_s: positive(need(stop.rest_speed_m_per_s, "stop.rest_speed_m_per_s")?, "stop.rest_speed_m_per_s")?,
            rest_window_s: positive(need(stop.rest_window_s, "stop.rest_window_s")?, "stop.rest_window_s")?,
            overlap_warning_ratio: positive(
                need(stop.overlap_warning_ratio, "stop.overlap_warning_ratio")?,
                "stop.overlap_warning_ratio",
            )?,
        },
        sleep: SleepSpec {
            enabled: need(sleep.enabled, "sleep.enabled")?,
            speed_m_per_s: positive(need(sleep.speed_m_per_s, "sleep.speed_m_per_s")?, "sleep.speed_m_per_s")?,
            force_ratio: positive(need(sleep.force_ratio, "sleep.force_ratio")?, "sleep.force_ratio")?,
            calm_time_s: positive(need(sleep.calm_time_s, "sleep.calm_time_s")?, "sleep.calm_time_s")?,
        },
        derived,
        effective_file,
    };
    super::cost::check(&scene)?;
    if scene.settle.quiet_time_s >= scene.settle.max_time_s {
        return Err(invalid(
            "settle.quiet_time_s",
            format!(
                "{} s is not shorter than settle.max_time_s = {} s: the bed could never be quiet for that long in time",
                scene.settle.quiet_time_s, scene.settle.max_time_s
            ),
        ));
    }
    Ok(scene)
}

/// The insertion region's area fraction and the lattice's jitter suit the protocol, and a row
/// of the jittered lattice holds at least two sites across the box.
fn check_insertion(protocol: Protocol, packing: f64, jitter: f64, radius_m: f64, width_m: f64) -> Result<(), SceneError> {
    use crate::bed::lattice::{jitter_radius_m, spacing_m, DENSEST_PACKING_FRACTION};
    if !(jitter.is_finite() && (0.0..=1.0).contains(&jitter)) {
        return Err(invalid("settle.lattice_jitter", format!("must be in [0, 1] (a fraction of the free gap between lattice neighbours; got {jitter})")));
    }
    match protocol {
        Protocol::Pour if !(packing.is_finite() && packing > 0.0 && packing <= 0.5) => Err(invalid(
            "settle.pour_packing_fraction",
            format!("must be in (0, 0.5]: random insertion jams near 0.55 (got {packing})"),
        )),
        Protocol::LatticeDrop => {
            if !(packing.is_finite() && packing > 0.0 && packing <= DENSEST_PACKING_FRACTION) {
                return Err(invalid(
                    "settle.pour_packing_fraction",
                    format!("must be in (0, {DENSEST_PACKING_FRACTION:.4}] with settle.protocol = \"lattice_drop\": the triangular lattice of touching discs is the densest (got {packing})"),
                ));
            }
            // A row must hold two sites, so that the odd rows (shifted by half a spacing) hold
            // one and the lattice has the area fraction asked for.
            let (spacing, jitter_m) = (spacing_m(radius_m, packing), jitter_radius_m(radius_m, packing, jitter));
            if !(spacing.is_finite() && jitter_m.is_finite() && width_m - 2.0 * (radius_m + jitter_m) >= spacing) {
                return Err(invalid(
                    "settle.pour_packing_fraction",
                    format!(
                        "{packing} sets a lattice spacing of {spacing:e} m; with discs of radius {radius_m} m moved by up to \
                         {jitter_m:e} m (settle.lattice_jitter = {jitter}) a row of the box's width {width_m} m holds fewer than two sites"
                    ),
                ));
            }
            Ok(())
        }
        Protocol::Pour | Protocol::SquareLatticeDrop => Ok(()),
    }
}

/// The square lattice keeps its discs apart whatever their offsets (spacing − 2 × offset ≥
/// the largest diameter) and a row holds at least two sites across the box.
fn check_square_lattice(spacing_m: f64, offset_m: f64, largest_radius_m: f64, width_m: f64) -> Result<(), SceneError> {
    let spacing = positive(spacing_m, "settle.square_lattice_spacing_m")?;
    let offset = non_negative(offset_m, "settle.square_lattice_offset_m")?;
    if spacing - 2.0 * offset < 2.0 * largest_radius_m {
        return Err(invalid(
            "settle.square_lattice_spacing_m",
            format!(
                "{spacing} m less twice settle.square_lattice_offset_m = {offset} m is below the largest bed diameter {} m: \
                 neighbours could overlap",
                2.0 * largest_radius_m
            ),
        ));
    }
    if crate::bed::square_lattice::sites_per_row(width_m, largest_radius_m + offset, spacing) < 2 {
        return Err(invalid(
            "settle.square_lattice_spacing_m",
            format!("{spacing} m leaves fewer than two sites in a row of the box's width {width_m} m"),
        ));
    }
    Ok(())
}
