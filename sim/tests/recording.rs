//! MCAP episode recordings: exact round trip, truncation, foreign files, format errors, atomic
//! writes and the size of a rendered episode.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;
use vtlift_sim::episode::Trajectory;
use vtlift_sim::record::{self, RecordError};

/// One rendered `ffb` episode on the first test condition, shared by all tests.
fn rendered() -> &'static Trajectory {
    static TRAJ: OnceLock<Trajectory> = OnceLock::new();
    TRAJ.get_or_init(|| {
        let mut env = vtlift_sim::env::LiftEnv::new(vtlift_sim::backend::BackendKind::Rapier, true)
            .expect("env");
        let cond = vtlift_sim::condition::study_test_conditions()[0].clone();
        let mut pol = vtlift_sim::policy::fixed("ffb").expect("ffb policy");
        let opts = vtlift_sim::episode::RunOptions {
            trajectory: true,
            ..Default::default()
        };
        let ep =
            vtlift_sim::episode::run_episode(&mut env, pol.as_mut(), &cond, opts).expect("episode");
        ep.trajectory.expect("trajectory requested")
    })
}

fn unrendered() -> Trajectory {
    let mut t = rendered().clone();
    t.observations.iter_mut().for_each(|o| o.rgb = None);
    t
}

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vtlift-recording-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A complete rendered recording in `d`.
fn good_file(d: &Path) -> PathBuf {
    let path = d.join("episode.mcap");
    record::write_mcap(rendered(), &path).expect("write");
    path
}

fn error_text(path: &Path) -> String {
    let read = record::read_mcap(path)
        .expect_err("read_mcap must fail")
        .to_string();
    let valid = record::validate(path)
        .expect_err("validate must fail")
        .to_string();
    assert_eq!(read, valid, "read_mcap and validate disagree");
    println!("{read}");
    read
}

/// Copies `src` to `dst` through the mcap library, letting `edit` drop or change messages
/// (`None` drops; the result is the new log time and payload) and `meta` change the
/// metadata records.
fn rewrite(
    src: &Path,
    dst: &Path,
    mut edit: impl FnMut(&str, u64, Vec<u8>) -> Option<(u64, Vec<u8>)>,
    mut meta: impl FnMut(&mut mcap::records::Metadata),
) {
    let bytes = std::fs::read(src).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let opts = mcap::WriteOptions::new().compression(None);
    let mut w = opts
        .create(std::io::BufWriter::new(std::fs::File::create(dst).unwrap()))
        .unwrap();
    for index in &summary.metadata_indexes {
        let mut m = mcap::read::metadata(&bytes, index).unwrap();
        meta(&mut m);
        w.write_metadata(&m).unwrap();
    }
    let mut channels = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let Some((log_time, data)) = edit(&m.channel.topic, m.log_time, m.data.into_owned()) else {
            continue;
        };
        let id = *channels.entry(m.channel.topic.clone()).or_insert_with(|| {
            let s = m.channel.schema.as_ref().unwrap();
            let sid = w.add_schema(&s.name, &s.encoding, &s.data).unwrap();
            w.add_channel(
                sid,
                &m.channel.topic,
                &m.channel.message_encoding,
                &BTreeMap::new(),
            )
            .unwrap()
        });
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time,
            publish_time: log_time,
        };
        w.write_to_known_channel(&header, &data).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn round_trip_is_exact_with_images() {
    let d = dir("round-trip");
    let path = d.join("episode.mcap");
    let traj = rendered();
    assert!(
        traj.observations.iter().all(|o| o.rgb.is_some()),
        "the episode is rendered"
    );
    let t0 = Instant::now();
    record::write_mcap(traj, &path).unwrap();
    let write_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let back = record::read_mcap(&path).unwrap();
    let read_s = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let summary = record::validate(&path).unwrap();
    let validate_s = t2.elapsed().as_secs_f64();
    println!(
        "write {:.1} ms, read {:.1} ms, validate {:.1} ms",
        write_s * 1e3,
        read_s * 1e3,
        validate_s * 1e3
    );
    assert!(back == *traj, "the trajectory read back differs");
    // Bit identity, not just ==: -0.0 == 0.0 would hide a lost sign.
    for (a, b) in back.observations.iter().zip(&traj.observations) {
        let bits = |o: &vtlift_sim::env::Observation| {
            let mut v: Vec<u64> = o
                .tactile
                .iter()
                .chain(&o.proprio)
                .chain(&o.cube_pose)
                .chain(&o.cube_velocity)
                .map(|x| x.to_bits())
                .collect();
            v.extend([o.height, o.support_force, o.time, o.reward].map(f64::to_bits));
            v
        };
        assert_eq!(bits(a), bits(b));
    }
    for (a, b) in back
        .actions
        .iter()
        .flatten()
        .zip(traj.actions.iter().flatten())
    {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    assert_eq!(summary.episode_id(), traj.condition.episode_id);
    assert_eq!(summary.condition, traj.condition);
    assert_eq!(
        (
            summary.observations,
            summary.actions,
            summary.substeps_per_action
        ),
        (151, 150, 25)
    );
    assert_eq!(summary.channel_counts["/camera/rgb"], 151);
    assert_eq!(summary.channel_counts["/substep/forces"], 3750);
    assert_eq!(summary.channel_counts["/action"], 150);
    assert_eq!(summary.duration_ns, 7_500_000_000);
    assert!(summary.rendered);
    assert!(!record::temp_path(&path).exists());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn round_trip_is_exact_without_images() {
    let d = dir("no-images");
    let path = d.join("episode.mcap");
    let traj = unrendered();
    record::write_mcap(&traj, &path).unwrap();
    assert_eq!(record::read_mcap(&path).unwrap(), traj);
    let s = record::validate(&path).unwrap();
    assert!(!s.rendered);
    assert!(!s.channel_counts.contains_key("/camera/rgb"));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn rendered_episode_file_size_is_reasonable() {
    let d = dir("size");
    let path = good_file(&d);
    let size = std::fs::metadata(&path).unwrap().len();
    let unrendered_path = d.join("plain.mcap");
    record::write_mcap(&unrendered(), &unrendered_path).unwrap();
    let plain = std::fs::metadata(&unrendered_path).unwrap().len();
    println!(
        "rendered episode: {size} bytes ({:.2} MiB); without images: {plain} bytes ({:.2} MiB)",
        size as f64 / 1048576.0,
        plain as f64 / 1048576.0
    );
    // 151 images: 1.78 MiB raw, 2.37 MiB as base64.
    assert!(size > 151 * 16384, "{size}");
    assert!(size < 6 * 1024 * 1024, "{size}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn truncated_files_say_truncated() {
    let d = dir("truncated");
    let path = good_file(&d);
    let bytes = std::fs::read(&path).unwrap();
    let n = bytes.len();
    // Magic (8), then the header record: opcode, u64 length, body.
    let header_end = 17 + u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    let mut cuts = vec![
        0,
        3,
        8,
        9,
        header_end,
        header_end + 1,
        n / 4,
        n / 2,
        3 * n / 4,
        n - 40,
        n - 9,
        n - 8,
        n - 1,
    ];
    cuts.extend((1..24).map(|k| k * n / 24 + k));
    let cut_path = d.join("cut.mcap");
    for cut in cuts {
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        let e = error_text(&cut_path);
        assert!(e.contains("truncated"), "cut at {cut} of {n}: {e}");
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn foreign_files_are_not_mcap() {
    let d = dir("foreign");
    let png = [
        0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n', 0, 0, 0, 13, b'I', b'H', b'D', b'R',
    ];
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let random: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    let cases: [(&str, &[u8]); 4] = [
        ("image.png", &png),
        ("random.bin", &random),
        ("notes.txt", b"id,seed\nid_000,1\n"),
        ("one.bin", b"M"),
    ];
    for (name, content) in cases {
        let p = d.join(name);
        std::fs::write(&p, content).unwrap();
        let e = error_text(&p);
        assert!(e.contains("not an MCAP file"), "{name}: {e}");
    }
    let missing = record::read_mcap(&d.join("absent.mcap")).unwrap_err();
    assert!(matches!(missing, RecordError::Io { .. }), "{missing}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn missing_channel_is_named() {
    let d = dir("missing-channel");
    let path = good_file(&d);
    let out = d.join("no-cube.mcap");
    rewrite(
        &path,
        &out,
        |topic, t, data| (topic != "/cube").then_some((t, data)),
        |_| {},
    );
    let e = error_text(&out);
    assert!(e.contains("missing channel `/cube`"), "{e}");
    // Images are required when the metadata says the episode was rendered.
    rewrite(
        &path,
        &out,
        |topic, t, data| (topic != "/camera/rgb").then_some((t, data)),
        |_| {},
    );
    let e = error_text(&out);
    assert!(e.contains("missing channel `/camera/rgb`"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn wrong_format_version_is_refused() {
    let d = dir("version");
    let path = good_file(&d);
    let out = d.join("v99.mcap");
    rewrite(
        &path,
        &out,
        |_, t, data| Some((t, data)),
        |m| {
            if m.name == "vtlift.format" {
                m.metadata.insert("version".into(), "99".into());
            }
        },
    );
    let e = error_text(&out);
    assert!(
        e.contains("unsupported recording format vtlift-episode version 99"),
        "{e}"
    );
    rewrite(
        &path,
        &out,
        |_, t, data| Some((t, data)),
        |m| {
            if m.name == "vtlift.format" {
                m.name = "other.format".into();
            }
        },
    );
    let e = error_text(&out);
    assert!(e.contains("missing metadata `vtlift.format`"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn wrong_counts_are_reported() {
    let d = dir("counts");
    let path = good_file(&d);
    let out = d.join("short.mcap");
    // The last observation's tactile message is gone: 150 instead of 151.
    rewrite(
        &path,
        &out,
        |topic, t, data| (topic != "/tactile" || t != 150 * 50_000_000).then_some((t, data)),
        |_| {},
    );
    let e = error_text(&out);
    assert!(
        e.contains("wrong count on `/tactile`: expected 151 messages, found 150"),
        "{e}"
    );
    // A whole episode recorded one action short.
    let mut short = unrendered();
    short.observations.pop();
    let err = record::write_mcap(&short, &d.join("never.mcap"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("expected 151 observations"), "{err}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn malformed_messages_name_channel_and_time() {
    let d = dir("malformed");
    let path = good_file(&d);
    let out = d.join("bad.mcap");
    let at = 7 * 50_000_000;
    rewrite(
        &path,
        &out,
        |topic, t, data| {
            Some((
                t,
                if topic == "/proprio" && t == at {
                    b"{\"eef_position\": 3}".to_vec()
                } else {
                    data
                },
            ))
        },
        |_| {},
    );
    let e = error_text(&out);
    assert!(
        e.contains("malformed message on `/proprio` at log time 350000000 ns"),
        "{e}"
    );
    // A message at a time the format does not use.
    rewrite(
        &path,
        &out,
        |topic, t, data| {
            Some((
                if topic == "/action" && t == at {
                    t + 1
                } else {
                    t
                },
                data,
            ))
        },
        |_| {},
    );
    let e = error_text(&out);
    assert!(e.contains("malformed message on `/action` at log time 350000001 ns: log time is not a multiple of 50 ms"), "{e}");
    // A corrupt image payload.
    rewrite(
        &path,
        &out,
        |topic, t, data| {
            Some((
                t,
                if topic == "/camera/rgb" && t == at {
                    String::from_utf8(data)
                        .unwrap()
                        .replace("\"data\":\"", "\"data\":\"!")
                        .into_bytes()
                } else {
                    data
                },
            ))
        },
        |_| {},
    );
    let e = error_text(&out);
    assert!(
        e.contains("malformed message on `/camera/rgb` at log time 350000000 ns"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn flipped_bytes_give_errors_not_panics() {
    let d = dir("flipped");
    let path = good_file(&d);
    let bytes = std::fs::read(&path).unwrap();
    let n = bytes.len();
    let out = d.join("flipped.mcap");
    // In the data section: the chunk CRCs catch it before any message is decoded.
    for k in 1..40 {
        let mut b = bytes.clone();
        let at = 8 + k * (n - 16) / 40;
        b[at] ^= 0x5a;
        std::fs::write(&out, &b).unwrap();
        let e = record::read_mcap(&out)
            .expect_err("flip went unnoticed")
            .to_string();
        assert!(
            e.contains("corrupt MCAP file: Chunk CRC failed"),
            "flip at {at}: {e}"
        );
    }
    // In the summary section and footer: some error (CRC, index, parse), never a panic, and
    // on one line.
    for k in (9..400).step_by(7) {
        let mut b = bytes.clone();
        b[n - k] ^= 0x5a;
        std::fs::write(&out, &b).unwrap();
        let e = record::read_mcap(&out)
            .expect_err("flip went unnoticed")
            .to_string();
        assert!(
            !e.contains('\n') && !e.contains('\u{1b}'),
            "flip at {}: {e:?}",
            n - k
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn atomic_write_replaces_only_on_success() {
    let d = dir("atomic");
    let path = d.join("episode.mcap");
    let tmp = record::temp_path(&path);
    assert_eq!(tmp, d.join("episode.mcap.tmp"));
    // A stale temporary file of a killed run is replaced, then renamed away.
    std::fs::write(&tmp, b"half a file").unwrap();
    let mut first = unrendered();
    first.method = "first".into();
    record::write_mcap(&first, &path).unwrap();
    assert!(!tmp.exists());
    assert_eq!(record::read_mcap(&path).unwrap().method, "first");
    // A successful write replaces the file.
    let mut second = unrendered();
    second.method = "second".into();
    record::write_mcap(&second, &path).unwrap();
    assert_eq!(record::read_mcap(&path).unwrap().method, "second");
    let before = std::fs::read(&path).unwrap();
    // A failed write leaves it untouched and no temporary behind.
    let mut bad = unrendered();
    bad.actions[3][6] = f64::NAN;
    let e = record::write_mcap(&bad, &path).unwrap_err().to_string();
    assert!(e.contains("action 3: component 6 is NaN"), "{e}");
    let mut bad = unrendered();
    bad.condition.mass = f64::INFINITY;
    assert!(record::write_mcap(&bad, &path).is_err());
    let mut bad = rendered().clone();
    bad.observations[5].rgb = None;
    assert!(record::write_mcap(&bad, &path).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert!(!tmp.exists());
    // A directory that does not exist is an I/O error, not a panic.
    let e = record::write_mcap(&first, &d.join("absent/episode.mcap")).unwrap_err();
    assert!(matches!(e, RecordError::Io { .. }), "{e}");
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("episode.mcap")]);
    std::fs::remove_dir_all(&d).ok();
}

/// Issue 15, defect 8: a full disk is reported with the OS's words, not the MCAP library's.
#[test]
fn a_full_disk_names_the_os_error() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        println!("SKIPPED: this system has no /dev/full to simulate a full disk");
        return;
    };
    let e = record::write_mcap_into(rendered(), full, Path::new("/dev/full")).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, RecordError::Io { .. }), "{text}");
    assert!(text.contains("No space left on device"), "{text}");
}

/// `docs/foxglove/vtlift-episode.json` (the README's Foxglove layout) names only topics a
/// recording has and message paths its messages carry: every panel would show data.
#[test]
fn the_foxglove_layout_shows_fields_a_recording_has() {
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/foxglove/vtlift-episode.json"),
        )
        .expect("the layout file"),
    )
    .expect("the layout is JSON");
    let d = dir("foxglove");
    let bytes = std::fs::read(good_file(&d)).unwrap();
    // The first message of every topic, as JSON.
    let mut first: std::collections::BTreeMap<String, serde_json::Value> = Default::default();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if !first.contains_key(&m.channel.topic) {
            first.insert(
                m.channel.topic.clone(),
                serde_json::from_slice(&m.data).unwrap(),
            );
        }
    }
    let mut checked = 0;
    let panels = layout["configById"].as_object().expect("configById");
    for (id, cfg) in panels {
        if let Some(topic) = cfg["imageMode"]["imageTopic"].as_str() {
            assert!(first.contains_key(topic), "{id}: no topic {topic}");
            assert_eq!(first[topic]["encoding"], "rgb8", "{id}");
            checked += 1;
        }
        for p in cfg["paths"].as_array().into_iter().flatten() {
            let path = p["value"].as_str().expect("a path value");
            // `/topic/name.field.sub`: the topic is the longest recorded prefix before a dot.
            let (topic, fields) = first
                .keys()
                .filter_map(|t| Some((t, path.strip_prefix(t.as_str())?.strip_prefix('.')?)))
                .max_by_key(|(t, _)| t.len())
                .unwrap_or_else(|| panic!("{id}: `{path}` names no recorded topic"));
            let mut v = &first[topic];
            for f in fields.split('.') {
                v = v
                    .get(f)
                    .unwrap_or_else(|| panic!("{id}: `{path}`: {topic} has no field `{f}`"));
            }
            assert!(v.is_number(), "{id}: `{path}` is not a number: {v}");
            checked += 1;
        }
    }
    // Every panel is placed in the layout tree.
    let tree = layout["layout"].to_string();
    for id in panels.keys() {
        assert!(
            tree.contains(&format!("\"{id}\"")),
            "{id} is not in the layout"
        );
    }
    assert!(checked >= 12, "only {checked} paths checked");
}

#[test]
fn the_content_hash_leaves_out_the_program_and_nothing_recorded() {
    use vtlift_sim::provenance::{PolicySource, Provenance};
    let d = dir("content");
    let mut t = unrendered();
    let cond = t.condition.clone();
    let prov = Provenance::new(PolicySource::fixed("ffb"), &cond, "rapier", "physics");
    let write = |t: &Trajectory, name: &str| {
        let p = d.join(name);
        record::write_mcap(t, &p).unwrap();
        (
            vtlift_files::sha256_file(&p).unwrap(),
            record::content_sha256(&p).unwrap(),
        )
    };
    t.provenance = Some(Provenance {
        program: "vtlift 0.1.0 (git 0123456789ab)".into(),
        ..prov.clone()
    });
    let (file_a, content_a) = write(&t, "a.mcap");
    // Another build of the same behaviour: the file differs, its content hash does not.
    t.provenance = Some(Provenance {
        program: "vtlift 0.1.0 (git ba9876543210-dirty)".into(),
        ..prov.clone()
    });
    let (file_b, content_b) = write(&t, "b.mcap");
    assert_ne!(file_a, file_b, "the program is in the file");
    assert_eq!(
        content_a, content_b,
        "the program is not in the content hash"
    );
    // Anything recorded changes it: one substep force, the seed in the provenance key.
    let mut force = t.clone();
    force.substeps[70][3].tactile[0] += 1e-9;
    assert_ne!(write(&force, "c.mcap").1, content_a);
    let mut seed = t.clone();
    seed.provenance.as_mut().unwrap().seed += 1;
    assert_ne!(write(&seed, "d.mcap").1, content_a);
    // And it is a reader like the others: a damaged file is an error, not a hash.
    let bytes = std::fs::read(d.join("a.mcap")).unwrap();
    std::fs::write(d.join("cut.mcap"), &bytes[..bytes.len() / 2]).unwrap();
    let e = record::content_sha256(&d.join("cut.mcap")).unwrap_err();
    assert!(matches!(e, RecordError::Truncated { .. }), "{e}");
    std::fs::remove_dir_all(&d).ok();
}
