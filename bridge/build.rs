//! Generates the ROS 1 message types of the live bridge from the vendored definitions in
//! `ros1_msgs/` (roslibrust's codegen; no ROS install needed).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR")?).join("ros1_msgs");
    let (source, inputs) =
        roslibrust::codegen::find_and_generate_ros_messages_without_ros_package_path(vec![root])?;
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?).join("ros1_msgs.rs");
    std::fs::write(out, source.to_string())?;
    for path in inputs {
        println!("cargo:rerun-if-changed={}", path.display());
    }
    println!("cargo:rerun-if-changed=ros1_msgs");
    Ok(())
}
