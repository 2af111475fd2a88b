//! A missing or corrupt model, or a missing ONNX Runtime library, gives an error that says
//! what to do.

use std::path::Path;

use lagoon_camera::vision::VisionError;
use lagoon_camera::vision::detector::{Detector, verifier_path};
use lagoon_camera::vision::runtime::{environment, find_library, repo_root};

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("lagoon-vision-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn missing_runtime_names_the_setup_command() {
    let missing = Path::new("/nonexistent/libonnxruntime.so");
    let err = environment(missing).expect_err("no library there");
    assert!(
        matches!(err, VisionError::RuntimeNotFound { .. }),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains("bash scripts/setup.sh") && text.contains("/nonexistent/libonnxruntime.so"),
        "{text}"
    );
    let model = Detector::default_model(&repo_root());
    let err = Detector::load(&model, missing, 1)
        .err()
        .expect("no runtime");
    assert!(err.to_string().contains("ORT_DYLIB_PATH"), "{err}");
}

#[test]
fn the_runtime_installed_by_setup_is_found() {
    let found = find_library(None, &repo_root()).expect("run scripts/setup.sh first");
    assert!(found.to_string_lossy().contains("libonnxruntime.so"));
}

#[test]
fn missing_model_says_where_to_get_one() {
    let library = find_library(None, &repo_root()).expect("run scripts/setup.sh first");
    let err = Detector::load(Path::new("/nonexistent/model.onnx"), &library, 1)
        .err()
        .expect("no model there");
    assert!(matches!(err, VisionError::ModelNotFound { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("/nonexistent/model.onnx") && text.contains("training/train.py"),
        "{text}"
    );
}

#[test]
fn corrupt_model_says_how_to_restore_it() {
    let root = repo_root();
    let library = find_library(None, &root).expect("run scripts/setup.sh first");
    let dir = scratch("corrupt");
    let model = dir.join("amussel_ssdlite.onnx");
    std::fs::write(&model, b"definitely not protobuf").expect("write");
    std::fs::copy(
        Detector::default_model(&root).with_extension("json"),
        model.with_extension("json"),
    )
    .expect("config");
    let err = Detector::load(&model, &library, 1).err().expect("corrupt");
    assert!(matches!(err, VisionError::ModelInvalid { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("git checkout") && text.contains("train.py"),
        "{text}"
    );
    // A model without its config is unusable too, and says so.
    std::fs::remove_file(model.with_extension("json")).expect("remove");
    let err = Detector::load(&model, &library, 1)
        .err()
        .expect("no config");
    assert!(err.to_string().contains("config"), "{err}");
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

/// A verifier beside the model is loaded with it; a corrupt one is named in the error, and a
/// model without one loads as a single-stage detector.
#[test]
fn corrupt_verifier_is_named_and_a_missing_one_is_optional() {
    let root = repo_root();
    let library = find_library(None, &root).expect("run scripts/setup.sh first");
    let dir = scratch("verifier");
    let model = dir.join("amussel_ssdlite.onnx");
    let committed = Detector::default_model(&root);
    for ext in ["onnx", "json"] {
        std::fs::copy(committed.with_extension(ext), model.with_extension(ext)).expect("copy");
    }
    let single = Detector::load(&model, &library, 1).expect("without a verifier");
    assert!(!single.has_verifier());
    assert_eq!(single.score_threshold(), single.config().score_threshold);
    let verifier = verifier_path(&model);
    assert_eq!(verifier, dir.join("amussel_ssdlite.verifier.onnx"));
    std::fs::write(&verifier, b"not a graph").expect("write");
    std::fs::copy(
        verifier_path(&committed).with_extension("json"),
        verifier.with_extension("json"),
    )
    .expect("config");
    let err = Detector::load(&model, &library, 1)
        .err()
        .expect("corrupt verifier");
    assert!(matches!(err, VisionError::ModelInvalid { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("amussel_ssdlite.verifier.onnx") && text.contains("verifier.py"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

#[test]
fn errors_cross_threads_for_anyhow() {
    fn send_sync<T: std::error::Error + Send + Sync + 'static>() {}
    send_sync::<VisionError>();
}
