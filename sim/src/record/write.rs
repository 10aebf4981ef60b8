//! Writing a trajectory as an MCAP file, atomically.
use super::json::{self, base64_encode};
use super::schema::{
    self, Action, Cube, Phase, Proprio, Quat, RawImage, Substep, Tactile, Time, Vec3,
};
use super::*;
use crate::env::{Observation, IMAGE_BYTES, IMAGE_SIZE};
use mcap::records::{MessageHeader, Metadata};
use std::fs::File;
use std::io::BufWriter;

/// Writes `traj` to `path` as an MCAP recording (see the [module docs](super) for the layout).
///
/// The file is written to [`temp_path`]`(path)` in the same directory, flushed, `fsync`ed and
/// renamed over `path`, and the directory is synced: a run killed at any point leaves either
/// the previous file or the complete new one under `path` (and possibly a stale `.tmp`, which
/// the next write replaces). On error the temporary file is removed and `path` is untouched.
///
/// The trajectory must have the protocol's shape (151 observations, 150 actions, 150 × 25
/// substeps, images on all observations or none, each 64 × 64 × 3 bytes) and only finite
/// numbers; otherwise [`RecordError::InvalidTrajectory`] is returned before anything is written.
pub fn write_mcap(traj: &Trajectory, path: &Path) -> Result<()> {
    check(traj, path)?;
    let tmp = temp_path(path);
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| RecordError::Io { path: p, source }
    };
    let result = (|| {
        let file = File::create(&tmp).map_err(io(&tmp))?;
        let file = encode(traj, BufWriter::with_capacity(1 << 20, file), &tmp)?;
        file.sync_all().map_err(io(&tmp))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(io(path))?;
        sync_dir(path);
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Encodes `traj` into an already open `file` (what [`write_mcap`] does between creating the
/// temporary file and renaming it; `label` names the file in errors). For tests that direct
/// a recording at a failing device such as `/dev/full`.
pub fn write_mcap_into(traj: &Trajectory, file: File, label: &Path) -> Result<()> {
    check(traj, label)?;
    encode(traj, BufWriter::with_capacity(1 << 20, file), label).map(drop)
}

/// Best-effort `fsync` of the directory holding `path`, so the rename itself is durable.
fn sync_dir(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Checks the shape and finiteness of a trajectory.
fn check(traj: &Trajectory, path: &Path) -> Result<()> {
    let bad = |detail: String| {
        Err(RecordError::InvalidTrajectory {
            path: path.to_path_buf(),
            detail,
        })
    };
    let n = traj.observations.len();
    if n != OBSERVATIONS || traj.actions.len() != ACTIONS || traj.substeps.len() != ACTIONS {
        return bad(format!(
            "expected {OBSERVATIONS} observations, {ACTIONS} actions and {ACTIONS} substep groups, got {n}, {} and {}",
            traj.actions.len(),
            traj.substeps.len()
        ));
    }
    if let Some(t) = traj.substeps.iter().position(|s| s.len() != SUBSTEPS) {
        return bad(format!(
            "action {t} has {} substeps, expected {SUBSTEPS}",
            traj.substeps[t].len()
        ));
    }
    let images = traj.observations.iter().filter(|o| o.rgb.is_some()).count();
    if images != 0 && images != n {
        return bad(format!(
            "{images} of {n} observations have images (all or none)"
        ));
    }
    let finite =
        |what: &str, index: usize, values: &[f64]| match values.iter().position(|v| !v.is_finite())
        {
            Some(k) => bad(format!("{what} {index}: component {k} is {}", values[k])),
            None => Ok(()),
        };
    for (i, o) in traj.observations.iter().enumerate() {
        if o.i != i {
            return bad(format!("observation {i} carries index {}", o.i));
        }
        if let Some(rgb) = &o.rgb {
            if rgb.len() != IMAGE_BYTES {
                return bad(format!(
                    "observation {i}: image has {} bytes, expected {IMAGE_BYTES}",
                    rgb.len()
                ));
            }
        }
        let scalars = [o.height, o.support_force, o.time, o.reward];
        for (what, v) in [
            ("tactile of observation", &o.tactile[..]),
            ("proprio of observation", &o.proprio[..]),
            ("cube_pose of observation", &o.cube_pose[..]),
            ("cube_velocity of observation", &o.cube_velocity[..]),
            (
                "vertical_contact_force of observation",
                &o.vertical_contact_force[..],
            ),
            (
                "substep_normal_peak of observation",
                &o.substep_normal_peak[..],
            ),
            (
                "height/support_force/time/reward of observation",
                &scalars[..],
            ),
        ] {
            finite(what, i, v)?;
        }
    }
    for (t, a) in traj.actions.iter().enumerate() {
        finite("action", t, a)?;
    }
    for (t, group) in traj.substeps.iter().enumerate() {
        for s in group {
            finite("substep forces of action", t, &s.tactile)?;
            finite(
                "substep forces of action",
                t,
                &[s.support_n, s.actuator_n[0], s.actuator_n[1]],
            )?;
        }
    }
    // The condition goes through JSON as a whole: check it comes back identical.
    let text =
        serde_json::to_string(&traj.condition).map_err(|e| RecordError::InvalidTrajectory {
            path: path.to_path_buf(),
            detail: e.to_string(),
        })?;
    if json::from_slice::<Condition>(text.as_bytes()).ok().as_ref() != Some(&traj.condition) {
        return bad("the condition does not survive JSON (a non-finite parameter?)".into());
    }
    Ok(())
}

/// Writes the MCAP stream and returns the underlying file, flushed.
fn encode(traj: &Trajectory, sink: BufWriter<File>, tmp: &Path) -> Result<File> {
    // The library's I/O variant hides the OS error ("No space left on device") in its
    // source; report it as the I/O error it is.
    let werr = |source| match source {
        mcap::McapError::Io(source) => RecordError::Io {
            path: tmp.to_path_buf(),
            source,
        },
        source => RecordError::Write {
            path: tmp.to_path_buf(),
            source,
        },
    };
    let options = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .library(format!(
            "vtlift-sim/{} ({})",
            env!("CARGO_PKG_VERSION"),
            mcap::LIBRARY_IDENTIFIER
        ));
    let mut w = options.create(sink).map_err(werr)?;
    let rendered = traj.observations.iter().all(|o| o.rgb.is_some());

    let mut ids = BTreeMap::new();
    for topic in TOPICS {
        if topic == TOPIC_RGB && !rendered {
            continue;
        }
        let (name, schema) = schema::schema_for(topic);
        let schema_text = serde_json::to_vec_pretty(&schema).expect("schema values serialise");
        let sid = w
            .add_schema(name, "jsonschema", &schema_text)
            .map_err(werr)?;
        let cid = w
            .add_channel(sid, topic, "json", &BTreeMap::new())
            .map_err(werr)?;
        ids.insert(topic, (cid, 0u32));
    }

    w.write_metadata(&Metadata {
        name: METADATA_FORMAT.into(),
        metadata: BTreeMap::from([
            ("format".into(), FORMAT_NAME.into()),
            ("version".into(), FORMAT_VERSION.to_string()),
        ]),
    })
    .map_err(werr)?;
    let condition = serde_json::to_string(&traj.condition).expect("checked condition serialises");
    let mut episode = BTreeMap::new();
    if let Some(p) = &traj.provenance {
        episode.insert(
            "provenance".to_string(),
            serde_json::to_string(p).expect("provenance serialises"),
        );
    }
    w.write_metadata(&Metadata {
        name: METADATA_EPISODE.into(),
        metadata: episode
            .into_iter()
            .chain([
                ("condition".into(), condition),
                ("episode_id".into(), traj.condition.episode_id.clone()),
                ("method".into(), traj.method.clone()),
                ("backend".into(), traj.backend.clone()),
                ("rendered".into(), rendered.to_string()),
                ("observations".into(), OBSERVATIONS.to_string()),
                ("actions".into(), ACTIONS.to_string()),
                ("substeps_per_action".into(), SUBSTEPS.to_string()),
            ])
            .collect(),
    })
    .map_err(werr)?;

    let mut put = |topic: &'static str, log_time: u64, data: Vec<u8>| -> Result<()> {
        let (channel_id, seq) = ids.get_mut(topic).expect("channel added");
        let header = MessageHeader {
            channel_id: *channel_id,
            sequence: *seq,
            log_time,
            publish_time: log_time,
        };
        *seq += 1;
        w.write_to_known_channel(&header, &data).map_err(werr)
    };
    for (i, o) in traj.observations.iter().enumerate() {
        let at = observation_time_ns(i);
        if let Some(rgb) = &o.rgb {
            let img = RawImage {
                timestamp: Time::from_ns(at),
                frame_id: "camera".into(),
                width: IMAGE_SIZE as u32,
                height: IMAGE_SIZE as u32,
                encoding: "rgb8".into(),
                step: (IMAGE_SIZE * 3) as u32,
                data: base64_encode(rgb),
            };
            put(TOPIC_RGB, at, to_json(&img))?;
        }
        let [tac, proprio, cube, phase] = observation_messages(o);
        put(TOPIC_TACTILE, at, tac)?;
        put(TOPIC_PROPRIO, at, proprio)?;
        put(TOPIC_CUBE, at, cube)?;
        put(TOPIC_PHASE, at, phase)?;
        if i < ACTIONS {
            put(TOPIC_ACTION, at, to_json(&Action::new(i, &traj.actions[i])))?;
            for (j, s) in traj.substeps[i].iter().enumerate() {
                let msg = Substep {
                    t: i,
                    j,
                    tactile: Tactile::new(&s.tactile),
                    support_n: s.support_n,
                    actuator1_n: s.actuator_n[0],
                    actuator2_n: s.actuator_n[1],
                };
                put(TOPIC_SUBSTEP, substep_time_ns(i, j), to_json(&msg))?;
            }
        }
    }
    w.finish().map_err(werr)?;
    w.into_inner().into_inner().map_err(|e| RecordError::Io {
        path: tmp.to_path_buf(),
        source: e.into_error(),
    })
}

/// The `/tactile`, `/proprio`, `/cube` and `/phase` payloads of one observation.
fn observation_messages(o: &Observation) -> [Vec<u8>; 4] {
    let p = &o.proprio;
    let proprio = Proprio {
        eef_position: Vec3::new(&p[0..3]),
        hand_orientation: Quat::new(&p[3..7]),
        finger1_q: p[7],
        finger2_q: p[8],
    };
    let (pose, vel) = (&o.cube_pose, &o.cube_velocity);
    let cube = Cube {
        height: o.height,
        position: Vec3::new(&pose[0..3]),
        orientation: Quat::new(&pose[3..7]),
        angular_velocity: Vec3::new(&vel[0..3]),
        linear_velocity: Vec3::new(&vel[3..6]),
        support: o.support,
        support_force: o.support_force,
        finger1_contact: o.contact[0],
        finger2_contact: o.contact[1],
        finger1_vertical_force: o.vertical_contact_force[0],
        finger2_vertical_force: o.vertical_contact_force[1],
        slip: o.slip,
        success: o.success,
        grasp: o.grasp,
    };
    let phase = Phase {
        i: o.i,
        phase: o.phase,
        finger1_substep_normal_peak: o.substep_normal_peak[0],
        finger2_substep_normal_peak: o.substep_normal_peak[1],
        reward: o.reward,
        time: o.time,
    };
    [
        to_json(&Tactile::new(&o.tactile)),
        to_json(&proprio),
        to_json(&cube),
        to_json(&phase),
    ]
}

/// JSON encoding of a message. Serialising these plain structs cannot fail; `check` has made
/// sure every number is finite (serde_json would write `null` otherwise).
fn to_json<T: serde::Serialize>(msg: &T) -> Vec<u8> {
    serde_json::to_vec(msg).expect("message structs serialise")
}
