//! rapier's multibody cost against its number of dofs: the minimal scene behind issue 21's
//! profile (`sim/PROFILE.md`), written so it can go upstream as it is (rapier3d only).
//!
//! A fixed root and a chain of `n` revolute links (0.1 m boxes of 1 kg, axes alternating
//! between x and y), hanging under gravity, stepped at 0.002 s with one solver iteration as
//! vtlift steps the Panda; no contacts. Each row: microseconds per `PhysicsWorld::step` with
//! the chain as one reduced-coordinate multibody, and with the same chain as impulse joints.
//!
//! Usage: `cargo run --release -p vtlift-sim --example multibody_scaling [STEPS]`
use rapier3d::prelude::*;
use std::time::Instant;

fn world(n: usize, multibody: bool) -> PhysicsWorld {
    let mut pw = PhysicsWorld::new();
    pw.gravity = Vector::new(0.0, 0.0, -9.81);
    pw.integration_parameters.dt = 0.002;
    pw.integration_parameters.num_solver_iterations = 1;
    let mut parent = pw.bodies.insert(RigidBodyBuilder::fixed());
    for i in 0..n {
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -0.1 * (i as f32 + 1.0)))
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                1.0,
                Vector::new(1e-3, 1e-3, 1e-3),
            ))
            .can_sleep(false);
        let child = pw.bodies.insert(body);
        let axis = if i % 2 == 0 { Vector::X } else { Vector::Y };
        let joint = RevoluteJointBuilder::new(axis)
            .local_anchor1(Vector::new(0.0, 0.0, -0.05))
            .local_anchor2(Vector::new(0.0, 0.0, 0.05))
            .contacts_enabled(false);
        if multibody {
            pw.multibody_joints.insert(parent, child, joint, true);
        } else {
            pw.impulse_joints.insert(parent, child, joint, true);
        }
        parent = child;
    }
    // A little motion, so no step is a rest state.
    pw.bodies[parent].set_linvel(Vector::new(0.3, 0.2, 0.0), true);
    pw
}

fn us_per_step(n: usize, multibody: bool, steps: usize) -> f64 {
    let mut pw = world(n, multibody);
    for _ in 0..100 {
        pw.step();
    }
    let t = Instant::now();
    for _ in 0..steps {
        pw.step();
    }
    t.elapsed().as_secs_f64() / steps as f64 * 1e6
}

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("STEPS: a whole number"))
        .unwrap_or(5000);
    println!("rapier3d multibody vs impulse-joint chain, {steps} steps of 0.002 s, one thread");
    println!("| dofs | multibody µs/step | impulse joints µs/step | multibody ÷ impulse |");
    println!("|---:|---:|---:|---:|");
    for n in [3, 5, 7, 9, 11, 13, 15] {
        let m = us_per_step(n, true, steps);
        let i = us_per_step(n, false, steps);
        println!("| {n} | {m:.1} | {i:.1} | {:.2} |", m / i);
    }
}
