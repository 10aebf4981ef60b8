//! safetensors round trip and every error case (never a panic on bad input).

use std::collections::{BTreeMap, HashMap};

use vtlift_learning::checkpoint::read_metadata;
use vtlift_learning::{Error, ParamStore, Tensor};

fn store() -> ParamStore {
    let mut ps = ParamStore::new();
    ps.add(
        "encoder.fusion.0.weight",
        Tensor::from_fn(&[3, 2], |i| i as f32 * 0.5 - 1.0),
    );
    ps.add(
        "encoder.fusion.0.bias",
        Tensor::new(&[3], vec![0.1, -0.2, 0.3]).unwrap(),
    );
    ps.add_buffer("tactile_mean", Tensor::new(&[2], vec![5.0, 6.0]).unwrap());
    ps
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "vtlift-ckpt-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn round_trip_restores_values_buffers_and_metadata() {
    let d = dir();
    let path = d.join("model.safetensors");
    let ps = store();
    let meta = BTreeMap::from([
        ("step".to_string(), "1200".to_string()),
        ("variant".to_string(), "vision".to_string()),
    ]);
    ps.save(&path, &meta).unwrap();
    // Atomic write: no temporary file is left next to the checkpoint.
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
    let mut other = store();
    let w = other.id("encoder.fusion.0.weight").unwrap();
    other.set_value(w, Tensor::zeros(&[3, 2])).unwrap();
    let tm = other.buffer_id("tactile_mean").unwrap();
    other.set_buffer(tm, Tensor::zeros(&[2])).unwrap();
    let got = other.load(&path).unwrap();
    assert_eq!(got, meta);
    assert_eq!(read_metadata(&path).unwrap(), meta);
    for ((n1, t1), (n2, t2)) in ps.named_tensors().zip(other.named_tensors()) {
        assert_eq!(n1, n2);
        assert_eq!(t1, t2);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

fn write_raw(
    path: &std::path::Path,
    tensors: Vec<(&str, safetensors::Dtype, Vec<usize>, Vec<u8>)>,
) {
    let views: Vec<(String, safetensors::tensor::TensorView<'_>)> = tensors
        .iter()
        .map(|(n, dt, s, b)| {
            (
                n.to_string(),
                safetensors::tensor::TensorView::new(*dt, s.clone(), b).unwrap(),
            )
        })
        .collect();
    let bytes = safetensors::tensor::serialize(views, None::<HashMap<String, String>>).unwrap();
    std::fs::write(path, bytes).unwrap();
}

fn f32_bytes(n: usize) -> Vec<u8> {
    (0..n).flat_map(|i| (i as f32).to_le_bytes()).collect()
}

#[test]
fn every_bad_file_is_a_clear_error_and_leaves_the_store_unchanged() {
    let d = dir();
    let good = d.join("good.safetensors");
    store().save(&good, &BTreeMap::new()).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let check_unchanged = |ps: &ParamStore| {
        let fresh = store();
        assert!(ps
            .named_tensors()
            .zip(fresh.named_tensors())
            .all(|(a, b)| a == b));
    };

    // Missing file.
    let mut ps = store();
    assert!(matches!(
        ps.load(d.join("absent.safetensors")),
        Err(Error::Io { .. })
    ));
    // Truncated at several points.
    for cut in [0, 4, 8, 20, bytes.len() / 2, bytes.len() - 1] {
        let p = d.join("cut.safetensors");
        std::fs::write(&p, &bytes[..cut]).unwrap();
        assert!(
            matches!(ps.load(&p), Err(Error::Format { .. })),
            "cut at {cut}"
        );
        check_unchanged(&ps);
    }
    // Foreign files.
    for junk in [
        b"PK\x03\x04 this is a zip".to_vec(),
        vec![0xff; 64],
        b"{\"not\": \"safetensors\"}".to_vec(),
    ] {
        let p = d.join("junk.safetensors");
        std::fs::write(&p, junk).unwrap();
        assert!(matches!(ps.load(&p), Err(Error::Format { .. })));
    }
    // Missing tensor.
    let p = d.join("missing.safetensors");
    write_raw(
        &p,
        vec![(
            "encoder.fusion.0.weight",
            safetensors::Dtype::F32,
            vec![3, 2],
            f32_bytes(6),
        )],
    );
    assert!(
        matches!(ps.load(&p), Err(Error::MissingTensor { ref name, .. }) if name == "encoder.fusion.0.bias")
    );
    check_unchanged(&ps);
    // Wrong shape.
    write_raw(
        &p,
        vec![
            (
                "encoder.fusion.0.weight",
                safetensors::Dtype::F32,
                vec![2, 3],
                f32_bytes(6),
            ),
            (
                "encoder.fusion.0.bias",
                safetensors::Dtype::F32,
                vec![3],
                f32_bytes(3),
            ),
            (
                "tactile_mean",
                safetensors::Dtype::F32,
                vec![2],
                f32_bytes(2),
            ),
        ],
    );
    assert!(
        matches!(ps.load(&p), Err(Error::TensorShape { ref expected, ref found, .. }) if expected == &[3, 2] && found == &[2, 3])
    );
    // Wrong dtype.
    write_raw(
        &p,
        vec![
            (
                "encoder.fusion.0.weight",
                safetensors::Dtype::F64,
                vec![3, 2],
                vec![0; 48],
            ),
            (
                "encoder.fusion.0.bias",
                safetensors::Dtype::F32,
                vec![3],
                f32_bytes(3),
            ),
            (
                "tactile_mean",
                safetensors::Dtype::F32,
                vec![2],
                f32_bytes(2),
            ),
        ],
    );
    assert!(matches!(ps.load(&p), Err(Error::Dtype { .. })));
    // Unexpected extra tensor.
    write_raw(
        &p,
        vec![
            (
                "encoder.fusion.0.weight",
                safetensors::Dtype::F32,
                vec![3, 2],
                f32_bytes(6),
            ),
            (
                "encoder.fusion.0.bias",
                safetensors::Dtype::F32,
                vec![3],
                f32_bytes(3),
            ),
            (
                "tactile_mean",
                safetensors::Dtype::F32,
                vec![2],
                f32_bytes(2),
            ),
            (
                "decoder.0.weight",
                safetensors::Dtype::F32,
                vec![1],
                f32_bytes(1),
            ),
        ],
    );
    assert!(
        matches!(ps.load(&p), Err(Error::UnexpectedTensor { ref name, .. }) if name == "decoder.0.weight")
    );
    check_unchanged(&ps);
    // Errors print the file and the problem.
    let msg = ps.load(&p).unwrap_err().to_string();
    assert!(
        msg.contains("decoder.0.weight") && msg.contains("safetensors"),
        "{msg}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn duplicate_names_are_rejected() {
    let mut ps = store();
    assert!(matches!(
        ps.try_add("encoder.fusion.0.bias", Tensor::zeros(&[1])),
        Err(Error::DuplicateName(_))
    ));
    assert!(matches!(
        ps.try_add_buffer("tactile_mean", Tensor::zeros(&[1])),
        Err(Error::DuplicateName(_))
    ));
}

/// Issue 15, defect 3: one NaN in a weight is refused at load, naming tensor and element.
#[test]
fn non_finite_weights_are_refused_naming_the_tensor() {
    let d = dir().join("nan");
    std::fs::create_dir_all(&d).unwrap();
    for (bad, what) in [(f32::NAN, "NaN"), (f32::INFINITY, "inf")] {
        let mut ps = store();
        let w = ps.id("encoder.fusion.0.weight").unwrap();
        let mut t = Tensor::from_fn(&[3, 2], |i| i as f32);
        t.data_mut()[4] = bad;
        ps.set_value(w, t).unwrap();
        let path = d.join(format!("{what}.safetensors"));
        ps.save(&path, &BTreeMap::new()).unwrap();
        let mut fresh = store();
        let e = fresh.load(&path).unwrap_err().to_string();
        assert!(
            e.contains("encoder.fusion.0.weight") && e.contains("element 4"),
            "{e}"
        );
        // The store is unchanged.
        for ((_, a), (_, b)) in fresh.named_tensors().zip(store().named_tensors()) {
            assert_eq!(a, b);
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue 15, defect 4: saving the same store and metadata twice gives the same bytes (the
/// metadata used to be written in hash-map order, which differs between maps).
#[test]
fn checkpoint_bytes_are_deterministic() {
    let ps = store();
    let meta = BTreeMap::from([
        ("format".to_string(), "x".to_string()),
        ("modality".to_string(), "vt".to_string()),
        ("seed".to_string(), "1".to_string()),
        ("step".to_string(), "7".to_string()),
    ]);
    let d = dir().join("det");
    std::fs::create_dir_all(&d).unwrap();
    let files: Vec<Vec<u8>> = (0..8)
        .map(|k| {
            let p = d.join(format!("m{k}.safetensors"));
            ps.save(&p, &meta).unwrap();
            assert_eq!(read_metadata(&p).unwrap(), meta);
            std::fs::read(&p).unwrap()
        })
        .collect();
    assert!(files.iter().all(|f| *f == files[0]));
    assert_eq!(files[0], ps.to_safetensors(&meta));
    std::fs::remove_dir_all(&d).unwrap();
}
