//! Writes the convex hull of a mesh file as an OBJ: how `assets/meshes/*_hull.obj` are made
//! from robosuite's collision meshes (see `scripts/get_gripper_hulls.sh`).
//!
//! Usage: `cargo run -p vtlift-sim --example convex_hull -- IN.stl OUT.obj "header line" ...`
use vtlift_sim::mesh;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output, header @ ..] = args.as_slice() else {
        return Err("usage: convex_hull IN OUT [HEADER LINE]...".into());
    };
    let bytes = std::fs::read(input).map_err(|e| format!("{input}: {e}"))?;
    let points = mesh::read_vertices(&bytes, input)?;
    let (v, f) = mesh::convex_hull(&points, input)?;
    let mut head = header.join("\n");
    head.push_str(&format!(
        "\nconvex hull of {} input vertices: {} vertices, {} triangles (parry3d convex_hull, f32)\n\
         source sha256 {}",
        points.len(),
        v.len(),
        f.len(),
        vtlift_files::sha256_hex(&bytes)
    ));
    vtlift_files::write_atomic(
        std::path::Path::new(output),
        mesh::write_obj(&head, &v, &f).as_bytes(),
    )?;
    eprintln!("{output}: {} vertices, {} triangles", v.len(), f.len());
    Ok(())
}
