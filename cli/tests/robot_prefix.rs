//! `--robot` names the same prefix on every command: a URDF file's robot name, as
//! `pfc-service --robot FILE` serves under, not the file's path.

use std::process::Command;

use pfc_tests::procs::{endpoint, free_port};

#[test]
fn a_urdf_path_names_the_service_by_its_robot() {
    let urdf = pfc_tests::outside::coman_urdf();
    let out = Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(["status", "--timeout-ms", "300", "--robot"])
        .arg(&urdf)
        .args(["--connect", &endpoint(free_port())])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    // CoMan's URDF names its robot "COMAN".
    assert!(
        err.contains("no pfc-service is alive under 'pfc/COMAN'"),
        "{err}"
    );
}

#[test]
fn a_robot_name_with_a_separator_is_made_one_chunk() {
    assert_eq!(
        pfc_cli::args::robot_name("coman23").unwrap(),
        "coman23".to_string()
    );
    let keys = pfc_proto::keys::Keys::for_robot("talos reduced/v2").unwrap();
    assert_eq!(keys.prefix(), "pfc/talos_reduced_v2");
}
