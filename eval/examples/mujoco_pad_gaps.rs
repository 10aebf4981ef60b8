//! Whether MuJoCo 3.3.7's box–box collider drops pad contacts that are there: runs one
//! method on one condition on the MuJoCo backend, replays it substep by substep, and for
//! each finger pad compares the pad–box contacts MuJoCo generated with the pad–box signed
//! distance that parry3d computes from MuJoCo's own geom poses and sizes.
//!
//! A substep where parry finds the pad penetrating the box but MuJoCo reports no contact
//! for that pair would be a contact the collider missed. On the slipping boxes where MuJoCo
//! shows one-substep force peaks there are none: the pad MuJoCo gives no contact is really a
//! few µm off the box, which rattles between the pads (`sim/CALIBRATION.md`, "What the
//! remaining disagreements are").
//!
//! Usage: `cargo run --release --features mujoco -p vtlift-eval --example mujoco_pad_gaps --
//! CONDITIONS INDEX METHOD`, e.g. `-- sample:combined_ood:9100000:60 47 ffb`.
use parry3d::math::{Mat3, Pose3, Rot3, Vec3};
use parry3d::shape::Cuboid;
use vtlift_sim::backend::{BackendKind, Engine};
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};
use vtlift_sim::mujoco::{MjSim, MujocoBackend, ObjKind};
use vtlift_sim::scene::SUBSTEPS;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Pads penetrating deeper than this without a MuJoCo contact count as missed (m).
const MISS_DEPTH: f64 = 1e-5;

/// A geom's pose relative to `origin` (f32 for parry, so taken near the box) and half sizes.
fn geom(mj: &MjSim, g: usize, origin: [f64; 3]) -> Result<(Pose3, Cuboid)> {
    let p = mj.geom_xpos(g)?;
    let t = Vec3::new(
        (p[0] - origin[0]) as f32,
        (p[1] - origin[1]) as f32,
        (p[2] - origin[2]) as f32,
    );
    // MuJoCo's matrix is row-major; glam's constructor takes columns.
    let m = mj.geom_xmat(g)?.map(|v| v as f32);
    let r = Rot3::from_mat3(&Mat3::from_cols_array(&m).transpose()).normalize();
    let h = mj.geom_size(g)?;
    Ok((
        Pose3::from_parts(t, r),
        Cuboid::new(Vec3::new(h[0] as f32, h[1] as f32, h[2] as f32)),
    ))
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 3 {
        return Err("usage: CONDITIONS INDEX METHOD".into());
    }
    let index: usize = args[1].parse()?;
    let condition = vtlift_eval::conditions::resolve(&args[0])?
        .into_iter()
        .nth(index)
        .ok_or("INDEX is past the end of the set")?;
    let engine = || Engine::from(BackendKind::Mujoco);
    let policy = || vtlift_sim::policy::fixed(&args[2]).ok_or("METHOD: a fixed controller");
    let mut env = LiftEnv::new(engine(), false)?;
    let opts = RunOptions {
        trajectory: true,
        no_images: true,
        ..Default::default()
    };
    let ep = run_episode(&mut env, policy()?.as_mut(), &condition, opts)?;
    let tr = ep.trajectory.ok_or("no trajectory")?;
    // The episode's peak substep, whose lead-up is printed.
    let at = tr.peak_substep();
    let window = at.1.saturating_sub(12)..=at.1 + 3;

    let mut env = LiftEnv::new(engine(), false)?;
    env.reset(&condition)?;
    println!(
        "{} on {} (MuJoCo): peak {:.2} N at substep {}; the substeps before it, and any missed contact",
        args[2], condition.episode_id, at.0, at.1
    );
    println!("substep | finger normal N (1 / 2) | pad 1: contacts, parry distance mm | pad 2");
    let (mut near, mut missed, mut one_sided) = (0, 0, 0);
    for (t, action) in tr.actions.iter().enumerate() {
        let sim = env.sim_mut();
        sim.begin_action(action)?;
        for j in 0..SUBSTEPS {
            let s = sim.substep(j)?;
            let k = t * SUBSTEPS + j;
            if s.tactile.values != tr.substeps[t][j].tactile {
                return Err(format!("replay left the recorded episode at substep {k}").into());
            }
            let mj = sim
                .backend()
                .as_any()
                .downcast_ref::<MujocoBackend>()
                .and_then(MujocoBackend::mj)
                .ok_or("not the MuJoCo backend")?;
            let id = |name: &str| {
                mj.name_to_id(ObjKind::Geom, name)
                    .ok_or_else(|| format!("no geom `{name}`"))
            };
            let cube = id(vtlift_sim::mjcf::CUBE_GEOM)?;
            let origin = mj.geom_xpos(cube)?;
            let (cube_pose, cube_shape) = geom(mj, cube, origin)?;
            let contacts = mj.contacts();
            let mut row = Vec::new();
            let mut any_near = false;
            let mut miss_now = false;
            for link in vtlift_sim::scene::PAD_LINKS {
                let pad = id(&vtlift_sim::mjcf::link_geom_name(link, 0))?;
                let (pad_pose, pad_shape) = geom(mj, pad, origin)?;
                let d =
                    parry3d::query::contact(&pad_pose, &pad_shape, &cube_pose, &cube_shape, 1e-4)?
                        .map(|c| c.dist as f64);
                let n = contacts
                    .iter()
                    .filter(|c| c.geom.contains(&pad) && c.geom.contains(&cube))
                    .count();
                if let Some(d) = d {
                    any_near = true;
                    if n == 0 && d < -MISS_DEPTH {
                        miss_now = true;
                    }
                }
                row.push((n, d));
            }
            let normal = [s.tactile.values[0], s.tactile.values[3]];
            if any_near {
                near += 1;
                if miss_now {
                    missed += 1;
                }
                if (row[0].0 == 0) != (row[1].0 == 0) {
                    one_sided += 1;
                }
                if miss_now || window.contains(&k) {
                    let cell = |(n, d): (usize, Option<f64>)| match d {
                        Some(d) => format!("{n}, {:+.3}", d * 1e3),
                        None => format!("{n}, —"),
                    };
                    println!(
                        "{k:>7} | {:5.2} / {:5.2} | {} | {}{}",
                        normal[0],
                        normal[1],
                        cell(row[0]),
                        cell(row[1]),
                        if miss_now { "  ← missed" } else { "" }
                    );
                }
            }
        }
    }
    println!(
        "{near} substeps with a pad within 0.1 mm of the box: in {one_sided} only one pad touches \
         it; in {missed} a pad penetrates it by more than {MISS_DEPTH} m with no MuJoCo contact"
    );
    Ok(())
}
