//! The bridge between the engine's observer calls and the MCAP log: sim types in, log messages out.

use gdamp_record::{messages as msg, BoxShape, LogWriter};
use gdamp_scene::metadata::{EngineConstants, Resumed, RunMetadata, Tangential};
use gdamp_sim::drive::{BaseBooks, ContainerState, StructureState};
use gdamp_sim::energy::{Accumulators, EnergySample};
use gdamp_sim::observer::{Frame, Observer, ObserverError, PeriodSummary, Sampling, WallSample};
use gdamp_sim::snapshot::Snapshot;
use gdamp_sim::walls::Outline;
use gdamp_sim::{Simulation, Vec3};

use crate::watch::{Unwatched, Watch};

/// Writes everything the engine reports to a log; flushes at every period end (after the
/// period's snapshot, if one is due) so a kill loses at most one period.
pub struct Recorder<'w> {
    pub writer: LogWriter,
    pub periods: Vec<PeriodSummary>,
    /// Told of the steps done and of every period once it is flushed to the log.
    pub watch: Box<dyn Watch + 'w>,
    /// The step the run is planned to end at, when it goes a period at a time (progress).
    pub planned_end: u64,
    snapshot_every_periods: u32,
    /// A period whose snapshot is due: flushed and reported with it.
    unflushed: Option<PeriodSummary>,
    /// Whether the log's scene has the container's mesh walls.
    mesh_drawn: bool,
}

impl<'w> Recorder<'w> {
    /// Records to `writer` what the engine reports on `sampling`'s grid.
    pub fn new(writer: LogWriter, sampling: &Sampling) -> Recorder<'w> {
        Recorder {
            writer,
            periods: Vec::new(),
            watch: Box::new(Unwatched),
            planned_end: 0,
            snapshot_every_periods: sampling.snapshot_every_periods,
            unflushed: None,
            mesh_drawn: false,
        }
    }

    /// Ends the current chunk: everything so far survives a kill. Then says so.
    fn flush(&mut self, p: &PeriodSummary) -> Result<(), ObserverError> {
        self.writer.flush()?;
        self.watch.period(p);
        Ok(())
    }
}

fn xyz(v: &Vec3) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

impl Observer for Recorder<'_> {
    fn wall(&mut self, s: &WallSample) -> Result<(), ObserverError> {
        self.writer.write_wall(&msg::WallSample {
            time: s.time,
            step: s.step,
            position: s.position,
            velocity: s.velocity,
            force: xyz(&s.force).to_vec(),
            wall_force: s.wall_force.iter().flat_map(xyz).collect(),
            work: s.work,
            impulse: xyz(&s.impulse).to_vec(),
            contacts: s.contacts,
            wall_work: s.wall_work.clone(),
            wall_impulse: s.wall_impulse.iter().flat_map(xyz).collect(),
            wall_contacts: s.wall_contacts.clone(),
        })?;
        Ok(())
    }

    fn frame(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        let pack = |v: &[Vec3]| {
            v.iter()
                .flat_map(|x| [x[0] as f32, x[1] as f32, x[2] as f32])
                .collect::<Vec<f32>>()
        };
        let frame = msg::ParticleFrame {
            time: f.time,
            step: f.step,
            count: f.positions.len() as u32,
            radius: f.radius as f32,
            positions: pack(f.positions),
            velocities: pack(f.velocities),
            angular_velocities: pack(f.angular_velocities),
            radii: f.radii.iter().map(|r| *r as f32).collect(),
            box_centre: xyz(&f.container_centre).to_vec(),
        };
        // viewers draw the container from its outline
        let Outline { cuboids, triangles } = f.outline;
        if !self.mesh_drawn && !triangles.is_empty() {
            let corners: Vec<[[f64; 3]; 3]> =
                triangles.iter().map(|t| t.map(|p| xyz(&p))).collect();
            self.writer.set_mesh(&corners);
            self.mesh_drawn = true;
        }
        let boxes: Vec<BoxShape> = cuboids
            .iter()
            .map(|c| BoxShape {
                centre: xyz(&c.centre),
                size: xyz(&c.size),
            })
            .collect();
        self.writer
            .write_frame(&frame, &boxes, xyz(&f.container_centre))?;
        Ok(())
    }

    fn energy(&mut self, e: &EnergySample) -> Result<(), ObserverError> {
        self.writer.write_energy(&energy_message(e))?;
        Ok(())
    }

    fn period(&mut self, p: &PeriodSummary) -> Result<(), ObserverError> {
        self.writer.write_period(&period_message(p))?;
        self.periods.push(*p);
        // the engine takes the snapshot of a period right after its summary
        let every = self.snapshot_every_periods;
        if every > 0 && (p.index + 1).is_multiple_of(every) {
            self.unflushed = Some(*p);
            Ok(())
        } else {
            self.flush(p)
        }
    }

    fn snapshot(&mut self, s: &Snapshot) -> Result<(), ObserverError> {
        self.writer.write_snapshot(&snapshot_message(s))?;
        match self.unflushed.take() {
            Some(p) => self.flush(&p),
            None => Ok(self.writer.flush()?),
        }
    }

    fn progress(&mut self, step: u64, end: u64) {
        self.watch.steps(step, end.max(self.planned_end));
    }
}

pub fn period_message(p: &PeriodSummary) -> msg::PeriodSummary {
    msg::PeriodSummary {
        index: p.index,
        t_start: p.t_start,
        t_end: p.t_end,
        step_start: p.step_start,
        step_end: p.step_end,
        work: p.work,
        e_max: p.e_max,
        efficiency: p.efficiency,
    }
}

pub fn energy_message(e: &EnergySample) -> msg::EnergySample {
    msg::EnergySample {
        time: e.time,
        step: e.step,
        // Verlet's discrete kinetic energy, so the balance closes from the log alone
        kinetic_translational: e.kinetic_translational + e.kinetic_verlet_correction,
        kinetic_rotational: e.kinetic_rotational,
        elastic_normal: e.elastic_normal,
        elastic_tangential: e.elastic_tangential,
        potential_gravity: e.potential_gravity,
        dissipated_normal: e.dissipated_normal,
        dissipated_tangential: e.dissipated_tangential,
        dissipated_sliding: e.dissipated_sliding,
        wall_work: e.wall_work,
        initial_energy: e.initial_energy,
        contacts: e.contacts,
        wall_contacts: e.wall_contacts,
        max_overlap: e.max_overlap,
    }
}

pub fn snapshot_message(s: &Snapshot) -> msg::Snapshot {
    let mut m = msg::Snapshot::new(s.time, s.step);
    m.put_rows("position", &s.positions);
    m.put_rows("velocity", &s.velocities);
    m.put_rows("angular_velocity", &s.angular_velocities);
    m.put_rows("half_step_velocity", &s.half_step_velocities);
    m.put_rows(
        "half_step_angular_velocity",
        &s.half_step_angular_velocities,
    );
    m.put_rows("force", &s.forces);
    m.put_rows("torque", &s.torques);
    m.put_rows("reference_position", &s.reference);
    m.put_rows("pair_history", &s.pair_history);
    m.put_rows("wall_history", &s.wall_history);
    let wall_contacts: Vec<[u64; 2]> = s
        .wall_contact_ids
        .iter()
        .map(|c| [c[0] as u64, c[1] as u64])
        .collect();
    m.put_uint_rows("wall_contact_ids", &wall_contacts);
    m.put_rows("per_wall_force", &s.wall_force);
    let work_impulse: Vec<[f64; 4]> = s
        .wall_work
        .iter()
        .zip(&s.wall_impulse)
        .map(|(w, j)| [*w, j[0], j[1], j[2]])
        .collect();
    m.put_rows("per_wall_work_impulse", &work_impulse);
    m.put_rows("impulse", &[s.accumulators.impulse]);
    m.put_rows("wall_force", &[s.accumulators.wall_force]);
    m.put_rows("box_reference", &[s.box_reference]);
    let pairs: Vec<[u64; 2]> = s.pairs.iter().map(|p| [p[0] as u64, p[1] as u64]).collect();
    m.put_uint_rows("pairs", &pairs);
    // only a carried container has a state of its own (a sine drive's log is as before): a
    // row per mode, and the ground's books under base excitation
    if let Some(c) = &s.container {
        let rows: Vec<[f64; 10]> = c.modes.iter().map(|m| m.values()).collect();
        m.put_rows("container", &rows);
        if let Some(b) = &c.base {
            m.put_rows("base_books", &[[b.wall_force, b.wall_work]]);
        }
    }
    for (name, v) in Accumulators::SCALARS.iter().zip(s.accumulators.scalars()) {
        m.scalars.insert(name.to_string(), v);
    }
    m.scalars.insert("dt".into(), s.dt);
    m.scalars.insert("max_overlap".into(), s.max_overlap);
    m.scalars
        .insert("displacement_bound".into(), s.displacement_bound);
    m.counters.insert("list_builds".into(), s.list_builds);
    m.counters.insert("contacts".into(), s.contacts as u64);
    m.counters
        .insert("wall_contacts".into(), s.wall_contacts as u64);
    // only grains that differ keep books by contact type (other logs are as before)
    for (name, v) in [
        ("dissipated_by_contact", &s.dissipated_by_contact),
        ("pending_by_contact", &s.pending_by_contact),
    ] {
        if !v.is_empty() {
            m.put_rows(name, &v.iter().map(|x| [*x]).collect::<Vec<[f64; 1]>>());
        }
    }
    m
}

pub fn snapshot_from_message(m: &msg::Snapshot) -> Result<Snapshot, String> {
    let rows3 = |name: &str| {
        m.rows::<3>(name)
            .map(|r| r.to_vec())
            .ok_or_else(|| format!("snapshot lacks '{name}'"))
    };
    // five values a contact since the friction law places its stick-slip switches in a step
    let history = |name: &str| {
        m.rows::<5>(name).map(|r| r.to_vec()).ok_or_else(|| {
            if m.rows::<4>(name).is_some() {
                format!(
                    "snapshot '{name}' holds four values per contact: the log was written by a \
                     gdamp whose friction law differs, so it cannot be resumed; rerun the scene"
                )
            } else {
                format!("snapshot lacks '{name}'")
            }
        })
    };
    let scalar = |name: &str| {
        m.scalars
            .get(name)
            .copied()
            .ok_or_else(|| format!("snapshot lacks '{name}'"))
    };
    let counter = |name: &str| {
        m.counters
            .get(name)
            .copied()
            .ok_or_else(|| format!("snapshot lacks '{name}'"))
    };
    let mut acc = Accumulators::default();
    let mut v = [0.0; 8];
    for (x, name) in v.iter_mut().zip(Accumulators::SCALARS) {
        *x = scalar(name)?;
    }
    acc.set_scalars(v);
    acc.impulse = *rows3("impulse")?
        .first()
        .ok_or("snapshot 'impulse' is empty")?;
    acc.wall_force = *rows3("wall_force")?
        .first()
        .ok_or("snapshot 'wall_force' is empty")?;
    // logs written before walls had ids kept six histories per particle, one per box face
    let before_wall_ids = || {
        "snapshot has no wall contact ids: the log was written by a gdamp whose walls had no ids, \
         so it cannot be resumed; rerun the scene"
            .to_string()
    };
    let work_impulse = m
        .rows::<4>("per_wall_work_impulse")
        .ok_or_else(before_wall_ids)?;
    let wall_contact_ids = m
        .uint_rows::<2>("wall_contact_ids")
        .ok_or_else(before_wall_ids)?
        .iter()
        .map(|c| [c[0] as u32, c[1] as u32])
        .collect();
    let pairs = m
        .uint_rows::<2>("pairs")
        .ok_or("snapshot lacks 'pairs'")?
        .iter()
        .map(|p| [p[0] as u32, p[1] as u32])
        .collect();
    let by_contact = |name: &str| -> Vec<f64> {
        m.rows::<1>(name)
            .map_or(Vec::new(), |r| r.iter().map(|x| x[0]).collect())
    };
    Ok(Snapshot {
        dissipated_by_contact: by_contact("dissipated_by_contact"),
        pending_by_contact: by_contact("pending_by_contact"),
        step: m.step,
        time: m.time,
        dt: scalar("dt")?,
        positions: rows3("position")?,
        velocities: rows3("velocity")?,
        angular_velocities: rows3("angular_velocity")?,
        half_step_velocities: rows3("half_step_velocity")?,
        half_step_angular_velocities: rows3("half_step_angular_velocity")?,
        forces: rows3("force")?,
        torques: rows3("torque")?,
        reference: rows3("reference_position")?,
        pairs,
        pair_history: history("pair_history")?,
        wall_contact_ids,
        wall_history: history("wall_history")?,
        accumulators: acc,
        list_builds: counter("list_builds")?,
        displacement_bound: scalar("displacement_bound")?,
        box_reference: *rows3("box_reference")?
            .first()
            .ok_or("snapshot 'box_reference' is empty")?,
        wall_force: rows3("per_wall_force").map_err(|_| before_wall_ids())?,
        wall_work: work_impulse.iter().map(|r| r[0]).collect(),
        wall_impulse: work_impulse.iter().map(|r| [r[1], r[2], r[3]]).collect(),
        contacts: counter("contacts")? as u32,
        wall_contacts: counter("wall_contacts")? as u32,
        max_overlap: scalar("max_overlap")?,
        container: m.rows::<10>("container").map(|rows| StructureState {
            modes: rows.iter().map(ContainerState::from_values).collect(),
            base: m
                .rows::<2>("base_books")
                .and_then(|r| r.first())
                .map(|b| BaseBooks {
                    wall_force: b[0],
                    wall_work: b[1],
                }),
        }),
    })
}

/// The `gdamp` metadata record: program, scene and derived constants.
pub fn metadata(sim: &Simulation, resumed_from: Option<&str>) -> RunMetadata {
    let s = sim.scene();
    let c = sim.constants();
    RunMetadata {
        program: format!("gdamp {}", env!("CARGO_PKG_VERSION")),
        scene_toml: s.to_toml(),
        seed: Some(s.seed),
        dt: c.dt,
        steps_per_period: c.steps_per_period,
        e_max: Some(c.e_max),
        engine: Some(EngineConstants {
            model: s.contact.model.name().into(),
            tangential: if s.material.friction > 0.0 {
                Tangential::History
            } else {
                Tangential::None
            },
            dissipative_constant_particle: c.contacts.particle.dissipative_constant,
            dissipative_constant_wall: c.contacts.wall.dissipative_constant,
            reference_velocity: c.contacts.reference_velocity,
            hertz_time: c.hertz_time,
            dt_over_hertz_time: c.dt_over_hertz_time,
            particle_mass: c.particle_mass,
            total_mass: s.total_mass(),
        }),
        walls: sim.walls(),
        cavities: Some(sim.cavities().to_vec()),
        meshes: s.container.geometry.as_ref().map(|g| g.sources.clone()),
        start_unix_time: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
        resumed: resumed_from.map(|from| Resumed {
            from: from.into(),
            at_step: sim.step_index(),
        }),
        estimate: None,
    }
}
