//! Reading and validating recordings.
use super::json::{self, base64_decode};
use super::schema::{Action, Cube, Phase, Proprio, RawImage, Substep, Tactile};
use super::*;
use crate::env::{Observation, IMAGE_BYTES, IMAGE_SIZE};
use crate::episode::SubstepForces;
use mcap::sans_io::LinearReaderOptions;
use mcap::McapError;
use std::collections::BTreeSet;

/// Reads a recording written by [`write_mcap`] back into the identical [`Trajectory`].
///
/// Checks, in order: the MCAP framing (magic bytes, footer; [`RecordError::NotMcap`],
/// [`RecordError::Truncated`]), the summary, the format metadata
/// ([`RecordError::FormatVersion`]), every record and CRC while streaming
/// ([`RecordError::Corrupt`]), every message ([`RecordError::Malformed`]), the channels
/// ([`RecordError::MissingChannel`]) and the counts ([`RecordError::Count`]). Never panics on
/// bad input.
pub fn read_mcap(path: &Path) -> Result<Trajectory> {
    let bytes = read_file(path)?;
    decode(&bytes, path, true).map(|(traj, _)| traj)
}

/// Checks a recording as [`read_mcap`] does (every message is decoded, images included) but
/// keeps no images, and returns what it holds. An `Ok` means the file is a complete episode.
pub fn validate(path: &Path) -> Result<RecordingSummary> {
    let bytes = read_file(path)?;
    decode(&bytes, path, false).map(|(_, summary)| summary)
}

/// A recording's identity for reuse (what `stages.json` logs for it): SHA-256 over what it
/// records — its channels and schemas, its metadata with the provenance reduced to its
/// [`key`](crate::provenance::Provenance::key), and every message (channel, sequence, times,
/// bytes) in file order. The program that wrote it and the MCAP library named in its header
/// are informational and left out, so the same episode recorded by another build of the same
/// behaviour hashes alike; any change to what was recorded changes the hash. Reads the file
/// with every CRC checked, without decoding the messages.
pub fn content_sha256(path: &Path) -> Result<String> {
    let bytes = read_file(path)?;
    let summary = summary(&bytes, path)?;
    let mut h = vtlift_files::Sha256::default();
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    for c in channels {
        h.part(&c.id.to_le_bytes());
        h.part(c.topic.as_bytes());
        h.part(c.message_encoding.as_bytes());
        for (k, v) in &c.metadata {
            h.part(k.as_bytes());
            h.part(v.as_bytes());
        }
        if let Some(schema) = &c.schema {
            h.part(schema.name.as_bytes());
            h.part(schema.encoding.as_bytes());
            h.part(&schema.data);
        }
    }
    for index in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, index).map_err(|e| mcap_error(path, e))?;
        h.part(m.name.as_bytes());
        for (k, v) in &m.metadata {
            h.part(k.as_bytes());
            if k == "provenance" {
                let p: crate::provenance::Provenance =
                    json::from_slice(v.as_bytes()).map_err(|detail| {
                        RecordError::MalformedMetadata {
                            path: path.to_path_buf(),
                            name: format!("{}.provenance", m.name),
                            detail,
                        }
                    })?;
                h.part(
                    serde_json::to_string(&p.key())
                        .expect("provenance serialises")
                        .as_bytes(),
                );
            } else {
                h.part(v.as_bytes());
            }
        }
    }
    for message in mcap::io::MessageReader::new_with_options(
        std::io::Cursor::new(&bytes),
        reader_options(bytes.len()),
    ) {
        let m = message.map_err(|e| mcap_error(path, e))?;
        h.part(&m.channel.id.to_le_bytes());
        h.part(&m.sequence.to_le_bytes());
        h.part(&m.log_time.to_le_bytes());
        h.part(&m.publish_time.to_le_bytes());
        h.part(&m.data);
    }
    Ok(h.finish())
}

/// The bytes of the recording at `path`.
fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The summary section of a recording whose framing (magic bytes, footer) holds.
fn summary(bytes: &[u8], path: &Path) -> Result<mcap::Summary> {
    check_framing(bytes, path)?;
    mcap::Summary::read(bytes)
        .map_err(|e| mcap_error(path, e))?
        .ok_or_else(|| RecordError::Corrupt {
            path: path.to_path_buf(),
            detail: "no summary section (not written by the vtlift recorder)".into(),
        })
}

/// Every check the streaming reader can make: chunk, data and summary CRCs, nothing after
/// the end magic, no record longer than the file.
fn reader_options(len: usize) -> LinearReaderOptions {
    LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_check_finishes_after_end_magic(true)
        .with_record_length_limit(len)
}

/// Footer record: opcode, length and three fields (bytes).
const FOOTER_RECORD_LEN: usize = 1 + 8 + 8 + 8 + 4;
const MAGIC: &[u8] = mcap::MAGIC;

fn check_framing(bytes: &[u8], path: &Path) -> Result<()> {
    let p = path.to_path_buf();
    let head = &bytes[..bytes.len().min(MAGIC.len())];
    if !MAGIC.starts_with(head) {
        let shown: String = head
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<Vec<_>>()
            .join(" ");
        return Err(RecordError::NotMcap {
            path: p,
            detail: format!(
                "it starts with bytes {shown}, not the MCAP magic 89 4d 43 41 50 30 0d 0a"
            ),
        });
    }
    if bytes.len() < 2 * MAGIC.len() + FOOTER_RECORD_LEN {
        return Err(RecordError::Truncated {
            path: p,
            detail: format!(
                "only {} bytes, shorter than the smallest complete MCAP file",
                bytes.len()
            ),
        });
    }
    if !bytes.ends_with(MAGIC) {
        return Err(RecordError::Truncated {
            path: p,
            detail: format!(
                "the file ends at byte {} without the end magic: footer missing or cut off",
                bytes.len()
            ),
        });
    }
    Ok(())
}

/// Maps a library error to ours. [`check_framing`] has run, so the file is complete as far as
/// its end magic goes; the library's end-of-data errors still say "truncated" (a record
/// reaching past the end of the file).
fn mcap_error(path: &Path, e: McapError) -> RecordError {
    let p = path.to_path_buf();
    match e {
        McapError::UnexpectedEof | McapError::UnexpectedEoc | McapError::BadFooter => {
            RecordError::Truncated {
                path: p,
                detail: e.to_string(),
            }
        }
        McapError::BadMagic => RecordError::NotMcap {
            path: p,
            detail: e.to_string(),
        },
        other => {
            let detail = match std::error::Error::source(&other) {
                Some(cause) => format!("{other}: {}", one_line(&cause.to_string())),
                None => other.to_string(),
            };
            RecordError::Corrupt { path: p, detail }
        }
    }
}

/// binrw's parse errors print a multi-line, coloured backtrace; keep its messages on one line.
fn one_line(text: &str) -> String {
    let mut plain = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            // Skip an ANSI escape sequence up to its final letter.
            for d in chars.by_ref() {
                if d.is_ascii_alphabetic() {
                    break;
                }
            }
        } else {
            plain.push(c);
        }
    }
    let lines: Vec<&str> = plain
        .lines()
        .map(|l| {
            l.trim()
                .trim_start_matches(|c: char| c.is_ascii_digit() || c == ':')
                .trim()
        })
        .filter(|l| l.starts_with("Error:") || l.starts_with("While parsing"))
        .map(|l| l.trim_start_matches("Error:").trim())
        .collect();
    if lines.is_empty() {
        plain.split_whitespace().collect::<Vec<_>>().join(" ")
    } else {
        lines.join(", ")
    }
}

/// What the metadata records say.
struct Header {
    condition: Condition,
    method: String,
    backend: String,
    rendered: bool,
    provenance: Option<crate::provenance::Provenance>,
}

fn read_metadata(bytes: &[u8], summary: &mcap::Summary, path: &Path) -> Result<Header> {
    let p = || path.to_path_buf();
    let mut records = BTreeMap::new();
    for index in &summary.metadata_indexes {
        let m = mcap::read::metadata(bytes, index).map_err(|e| mcap_error(path, e))?;
        records.insert(m.name.clone(), m.metadata);
    }
    let record = |name: &str| {
        records
            .get(name)
            .ok_or_else(|| RecordError::MissingMetadata {
                path: p(),
                name: name.into(),
            })
    };
    let key = |rec: &BTreeMap<String, String>, rname: &str, k: &str| {
        rec.get(k)
            .cloned()
            .ok_or_else(|| RecordError::MissingMetadata {
                path: p(),
                name: format!("{rname}.{k}"),
            })
    };
    let format = record(METADATA_FORMAT)?;
    let (name, version) = (
        key(format, METADATA_FORMAT, "format")?,
        key(format, METADATA_FORMAT, "version")?,
    );
    if name != FORMAT_NAME || version != FORMAT_VERSION.to_string() {
        return Err(RecordError::FormatVersion {
            path: p(),
            found: format!("{name} version {version}"),
            expected: FORMAT_VERSION,
        });
    }
    let ep = record(METADATA_EPISODE)?;
    let malformed = |k: &str, detail: String| RecordError::MalformedMetadata {
        path: p(),
        name: format!("{METADATA_EPISODE}.{k}"),
        detail,
    };
    let condition =
        json::from_slice::<Condition>(key(ep, METADATA_EPISODE, "condition")?.as_bytes())
            .map_err(|e| malformed("condition", e))?;
    let rendered = match key(ep, METADATA_EPISODE, "rendered")?.as_str() {
        "true" => true,
        "false" => false,
        other => {
            return Err(malformed(
                "rendered",
                format!("`{other}` is not true or false"),
            ))
        }
    };
    for (k, expected) in [
        ("observations", OBSERVATIONS),
        ("actions", ACTIONS),
        ("substeps_per_action", SUBSTEPS),
    ] {
        let v = key(ep, METADATA_EPISODE, k)?;
        if v != expected.to_string() {
            return Err(malformed(
                k,
                format!("`{v}`, but a protocol episode has {expected}"),
            ));
        }
    }
    Ok(Header {
        condition,
        method: key(ep, METADATA_EPISODE, "method")?,
        backend: key(ep, METADATA_EPISODE, "backend")?,
        rendered,
        provenance: match ep.get("provenance") {
            None => None,
            Some(text) => {
                Some(json::from_slice(text.as_bytes()).map_err(|e| malformed("provenance", e))?)
            }
        },
    })
}

/// Per-observation slots being filled.
struct Slots {
    rgb: Vec<Option<Option<Vec<u8>>>>,
    tactile: Vec<Option<Tactile>>,
    proprio: Vec<Option<Proprio>>,
    cube: Vec<Option<Cube>>,
    phase: Vec<Option<Phase>>,
    action: Vec<Option<Action>>,
    substep: Vec<Option<Substep>>,
}

/// Puts `value` into `slots[k]`, refusing duplicates.
fn fill<T>(slots: &mut [Option<T>], k: usize, value: T) -> Result<(), String> {
    match slots.get_mut(k) {
        Some(slot @ None) => {
            *slot = Some(value);
            Ok(())
        }
        Some(Some(_)) => Err("duplicate message for this time".into()),
        None => Err("log time is past the end of the episode".into()),
    }
}

fn observation_index(log_time: u64) -> Result<usize, String> {
    if !log_time.is_multiple_of(OBSERVATION_PERIOD_NS) {
        return Err("log time is not a multiple of 50 ms".into());
    }
    Ok(usize::try_from(log_time / OBSERVATION_PERIOD_NS).unwrap_or(usize::MAX))
}

fn substep_index(log_time: u64) -> Result<(usize, usize), String> {
    let k = log_time / SUBSTEP_PERIOD_NS;
    if !log_time.is_multiple_of(SUBSTEP_PERIOD_NS) || k == 0 {
        return Err("log time is not t * 50 ms + (j + 1) * 2 ms".into());
    }
    let k = usize::try_from(k - 1).unwrap_or(usize::MAX);
    Ok((k / SUBSTEPS, k % SUBSTEPS))
}

fn decode_image(data: &[u8], log_time: u64, keep: bool) -> Result<Option<Vec<u8>>, String> {
    let img: RawImage = json::from_slice(data)?;
    let size = IMAGE_SIZE as u32;
    if (img.width, img.height, img.step, img.encoding.as_str()) != (size, size, 3 * size, "rgb8") {
        return Err(format!(
            "image is {}x{} {} step {}, expected {size}x{size} rgb8 step {}",
            img.width,
            img.height,
            img.encoding,
            img.step,
            3 * size
        ));
    }
    if u128::from(img.timestamp.sec) * 1_000_000_000 + u128::from(img.timestamp.nsec)
        != u128::from(log_time)
    {
        return Err(format!(
            "image timestamp {}.{:09} s differs from its log time",
            img.timestamp.sec, img.timestamp.nsec
        ));
    }
    let rgb = base64_decode(&img.data)?;
    if rgb.len() != IMAGE_BYTES {
        return Err(format!(
            "image data has {} bytes, expected {IMAGE_BYTES}",
            rgb.len()
        ));
    }
    Ok(keep.then_some(rgb))
}

/// Decodes one message of a known topic into the slots.
fn put(
    slots: &mut Slots,
    topic: &str,
    log_time: u64,
    data: &[u8],
    keep_images: bool,
) -> Result<(), String> {
    match topic {
        TOPIC_RGB => fill(
            &mut slots.rgb,
            observation_index(log_time)?,
            decode_image(data, log_time, keep_images)?,
        ),
        TOPIC_TACTILE => fill(
            &mut slots.tactile,
            observation_index(log_time)?,
            json::from_slice(data)?,
        ),
        TOPIC_PROPRIO => fill(
            &mut slots.proprio,
            observation_index(log_time)?,
            json::from_slice(data)?,
        ),
        TOPIC_CUBE => fill(
            &mut slots.cube,
            observation_index(log_time)?,
            json::from_slice(data)?,
        ),
        TOPIC_PHASE => {
            let i = observation_index(log_time)?;
            let m: Phase = json::from_slice(data)?;
            if m.i != i {
                return Err(format!(
                    "phase message carries i = {}, its log time says {i}",
                    m.i
                ));
            }
            fill(&mut slots.phase, i, m)
        }
        TOPIC_ACTION => {
            let t = observation_index(log_time)?;
            let m: Action = json::from_slice(data)?;
            if m.t != t {
                return Err(format!(
                    "action message carries t = {}, its log time says {t}",
                    m.t
                ));
            }
            fill(&mut slots.action, t, m)
        }
        _ => {
            let (t, j) = substep_index(log_time)?;
            let m: Substep = json::from_slice(data)?;
            if (m.t, m.j) != (t, j) {
                return Err(format!(
                    "substep message carries t = {}, j = {}, its log time says {t}, {j}",
                    m.t, m.j
                ));
            }
            fill(
                &mut slots.substep,
                t.saturating_mul(SUBSTEPS).saturating_add(j),
                m,
            )
        }
    }
}

fn decode(bytes: &[u8], path: &Path, keep_images: bool) -> Result<(Trajectory, RecordingSummary)> {
    let summary = summary(bytes, path)?;
    let header = read_metadata(bytes, &summary, path)?;

    let mut slots = Slots {
        rgb: vec![None; OBSERVATIONS],
        tactile: vec![None; OBSERVATIONS],
        proprio: vec![None; OBSERVATIONS],
        cube: vec![None; OBSERVATIONS],
        phase: vec![None; OBSERVATIONS],
        action: vec![None; ACTIONS],
        substep: vec![None; ACTIONS * SUBSTEPS],
    };
    let mut topics: BTreeSet<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut per_channel: BTreeMap<u16, u64> = BTreeMap::new();
    let (mut first, mut last) = (u64::MAX, 0u64);
    for message in mcap::io::MessageReader::new_with_options(
        std::io::Cursor::new(bytes),
        reader_options(bytes.len()),
    ) {
        let m = message.map_err(|e| mcap_error(path, e))?;
        let topic = m.channel.topic.as_str();
        topics.insert(topic.to_string());
        *counts.entry(topic.to_string()).or_default() += 1;
        *per_channel.entry(m.channel.id).or_default() += 1;
        (first, last) = (first.min(m.log_time), last.max(m.log_time));
        if !TOPICS.contains(&topic) {
            continue; // Another tool's channel: kept out of the trajectory.
        }
        let malformed = |detail: String| RecordError::Malformed {
            path: path.to_path_buf(),
            topic: topic.to_string(),
            log_time_ns: m.log_time,
            detail,
        };
        if m.channel.message_encoding != "json" {
            return Err(malformed(format!(
                "message encoding `{}`, expected `json`",
                m.channel.message_encoding
            )));
        }
        put(&mut slots, topic, m.log_time, &m.data, keep_images).map_err(malformed)?;
    }
    if let Some(stats) = &summary.stats {
        for (id, n) in &stats.channel_message_counts {
            if per_channel.get(id).copied().unwrap_or(0) != *n {
                return Err(RecordError::Corrupt {
                    path: path.to_path_buf(),
                    detail: format!(
                        "the summary lists {n} messages on channel {id}, the data section holds {}",
                        per_channel.get(id).copied().unwrap_or(0)
                    ),
                });
            }
        }
    }

    for topic in TOPICS {
        let required = topic != TOPIC_RGB || header.rendered;
        if required && !topics.contains(topic) {
            return Err(RecordError::MissingChannel {
                path: path.to_path_buf(),
                topic: topic.into(),
            });
        }
        let expected = match topic {
            TOPIC_RGB if !header.rendered => 0,
            TOPIC_ACTION => ACTIONS,
            TOPIC_SUBSTEP => ACTIONS * SUBSTEPS,
            _ => OBSERVATIONS,
        };
        let found = counts.get(topic).copied().unwrap_or(0);
        if found != expected {
            return Err(RecordError::Count {
                path: path.to_path_buf(),
                topic: topic.into(),
                expected,
                found,
            });
        }
    }

    let missing = || RecordError::Corrupt {
        path: path.to_path_buf(),
        detail: "a message slot is empty after the counts matched".into(),
    };
    let mut observations = Vec::with_capacity(OBSERVATIONS);
    for i in 0..OBSERVATIONS {
        let (tac, pro, cube, ph) = match (
            slots.tactile[i],
            slots.proprio[i],
            slots.cube[i],
            slots.phase[i],
        ) {
            (Some(a), Some(b), Some(c), Some(d)) => (a, b, c, d),
            _ => return Err(missing()),
        };
        let rgb = if header.rendered {
            slots.rgb[i].take().ok_or_else(missing)?
        } else {
            None
        };
        let e = pro.eef_position.to_array();
        let q = pro.hand_orientation.to_array();
        let (cp, cq) = (cube.position.to_array(), cube.orientation.to_array());
        let (w, v) = (
            cube.angular_velocity.to_array(),
            cube.linear_velocity.to_array(),
        );
        observations.push(Observation {
            i,
            rgb,
            tactile: tac.to_array(),
            proprio: [
                e[0],
                e[1],
                e[2],
                q[0],
                q[1],
                q[2],
                q[3],
                pro.finger1_q,
                pro.finger2_q,
            ],
            height: cube.height,
            support: cube.support,
            support_force: cube.support_force,
            contact: [cube.finger1_contact, cube.finger2_contact],
            vertical_contact_force: [cube.finger1_vertical_force, cube.finger2_vertical_force],
            cube_pose: [cp[0], cp[1], cp[2], cq[0], cq[1], cq[2], cq[3]],
            cube_velocity: [w[0], w[1], w[2], v[0], v[1], v[2]],
            slip: cube.slip,
            success: cube.success,
            grasp: cube.grasp,
            phase: ph.phase,
            substep_normal_peak: [
                ph.finger1_substep_normal_peak,
                ph.finger2_substep_normal_peak,
            ],
            time: ph.time,
            reward: ph.reward,
        });
    }
    let actions = slots
        .action
        .iter()
        .map(|a| a.map(Action::to_array).ok_or_else(missing))
        .collect::<Result<Vec<_>>>()?;
    let mut substeps = Vec::with_capacity(ACTIONS);
    for group in slots.substep.chunks(SUBSTEPS) {
        let forces = group
            .iter()
            .map(|s| {
                s.map(|s| SubstepForces {
                    tactile: s.tactile.to_array(),
                    support_n: s.support_n,
                    actuator_n: [s.actuator1_n, s.actuator2_n],
                })
                .ok_or_else(missing)
            })
            .collect::<Result<Vec<_>>>()?;
        substeps.push(forces);
    }

    let summary = RecordingSummary {
        format_version: FORMAT_VERSION,
        condition: header.condition.clone(),
        method: header.method.clone(),
        backend: header.backend.clone(),
        rendered: header.rendered,
        provenance: header.provenance.clone(),
        observations: OBSERVATIONS,
        actions: ACTIONS,
        substeps_per_action: SUBSTEPS,
        channel_counts: counts,
        duration_ns: last.saturating_sub(first),
        file_bytes: bytes.len() as u64,
    };
    let traj = Trajectory {
        condition: header.condition,
        method: header.method,
        backend: header.backend,
        observations,
        actions,
        substeps,
        provenance: header.provenance,
        decisions: Vec::new(),
        teaching_frames: Vec::new(),
        shadow_actions: Vec::new(),
    };
    Ok((traj, summary))
}
