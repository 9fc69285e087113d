//! What the tests read from outside the checkout: IIT's CoMan URDF (`../shared/robots/coman/`
//! beside the checkout), example-robot-data's robots and the MuJoCo plant's venv (both made by
//! `scripts/test`). A test that needs one that is absent fails, saying what to do: it is
//! never reported as passed without having run.

use std::path::{Path, PathBuf};

/// IIT's CoMan URDF: `../shared/robots/coman/coman_no_forearms.urdf` beside the checkout.
pub fn coman_urdf() -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/robots/coman/coman_no_forearms.urdf");
    assert!(
        path.exists(),
        "IIT's CoMan URDF is absent at {}: the tests read it from the shared/ folder beside \
         the checkout (../shared/robots/coman/)",
        path.display()
    );
    path
}

/// example-robot-data's `robots` folder, from `$EXAMPLE_ROBOT_DATA` (which `scripts/test`
/// sets from the venv it makes).
pub fn example_robot_data() -> PathBuf {
    let root = std::env::var_os("EXAMPLE_ROBOT_DATA").map(PathBuf::from);
    let root = root.unwrap_or_else(|| {
        panic!(
            "EXAMPLE_ROBOT_DATA is not set: run the tests with scripts/test, which makes the \
             venv of scripts/robots/requirements.txt and sets it to that venv's robots folder"
        )
    });
    assert!(
        root.is_dir(),
        "EXAMPLE_ROBOT_DATA={}: no such folder",
        root.display()
    );
    root
}

/// The MuJoCo plant's Python: `$PFC_MUJOCO_VENV/bin/python` (default venv
/// `/var/tmp/venv-mujoco`, which `scripts/test` makes from plants/mujoco/requirements.txt).
pub fn mujoco_python() -> PathBuf {
    let venv = std::env::var_os("PFC_MUJOCO_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/var/tmp/venv-mujoco"));
    let py = venv.join("bin/python");
    assert!(
        py.exists(),
        "no MuJoCo venv at {}: run the tests with scripts/test, which makes it from \
         plants/mujoco/requirements.txt (or set PFC_MUJOCO_VENV to such a venv)",
        venv.display()
    );
    py
}
