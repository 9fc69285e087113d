//! From a URDF to a scenario with the `pfc` binary: `pfc stand` writes an initial block,
//! `pfc scenario new` a scenario that `pfc scenario check` finds valid, and `pfc scenario
//! check` names the first error of a broken file by its JSON path.

use std::path::PathBuf;
use std::process::{Command, Output};

fn pfc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(args)
        .output()
        .expect("running pfc")
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("pfc-your-robot-{}-{name}", std::process::id()))
}

#[test]
fn pfc_stand_writes_an_initial_block() {
    let out = pfc(&["stand", "--robot", "coman23"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let initial = &doc["initial"];
    assert_eq!(initial["stand"], serde_json::json!(["l_foot", "r_foot"]));
    let knee = initial["joints"]["LKneeSag"].as_f64().unwrap();
    assert!(knee > 0.5 && knee < 0.8, "{knee}");
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("left sole 'l_sole': 0.200 × 0.100 m"),
        "{said}"
    );
}

/// The flags that override the search: a sole size, a sole frame.
#[test]
fn pfc_stand_takes_the_soles_given() {
    let out = pfc(&[
        "stand",
        "--robot",
        "coman23",
        "--sole-size",
        "0.16,0.08",
        "--left-sole",
        "l_sole",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("left sole 'l_sole': 0.160 × 0.080 m"),
        "{said}"
    );
    assert!(said.contains("(given)"), "{said}");
    let out = pfc(&["stand", "--robot", "coman23", "--sole-size", "0.16"]);
    assert_eq!(out.status.code(), Some(2));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("--sole-size takes LENGTH,WIDTH"), "{said}");
    let out = pfc(&["stand", "--robot", "coman23", "--left-sole", "l_soul"]);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("the robot has no frame 'l_soul'"), "{said}");
}

#[test]
fn pfc_stand_refuses_a_robot_without_feet_naming_the_flag() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../dynamics/tests/models/all_joints.urdf"
    );
    let out = pfc(&["stand", "--robot", urdf]);
    assert_eq!(out.status.code(), Some(2));
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("pass --left-sole and --right-sole"), "{said}");
}

/// Writes coman23's switch template to `file`.
fn new_switch(file: &std::path::Path) {
    let out = pfc(&[
        "scenario",
        "new",
        "--robot",
        "coman23",
        "--template",
        "switch",
        "-o",
        file.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_new_scenario_checks_valid() {
    let file = temp("switch.json");
    let f = file.to_str().unwrap();
    new_switch(&file);
    let out = pfc(&["scenario", "check", f]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("is valid"));
    let _ = std::fs::remove_file(&file);
}

/// The switch template with `change` made to it, checked: the error's text.
fn check_broken(tag: &str, change: impl FnOnce(&mut serde_json::Value)) -> String {
    let file = temp(&format!("{tag}.json"));
    let f = file.to_str().unwrap();
    new_switch(&file);
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    change(&mut doc);
    std::fs::write(&file, doc.to_string()).unwrap();
    let out = pfc(&["scenario", "check", f]);
    let _ = std::fs::remove_file(&file);
    assert_eq!(out.status.code(), Some(2), "{tag} was found valid");
    let said = String::from_utf8_lossy(&out.stderr).into_owned();
    eprintln!("{tag}: {said}");
    said
}

#[test]
fn check_names_the_first_error_by_its_json_path() {
    let said = check_broken("unknown_field", |d| {
        d["stack"]["tasks"][1]["kpp"] = 3.into()
    });
    assert!(
        said.contains("stack.tasks[1]: unknown field `kpp`"),
        "{said}"
    );
    let said = check_broken("wrong_type", |d| d["contact"]["damping"] = "soft".into());
    assert!(said.contains("contact.damping: invalid type"), "{said}");
    let said = check_broken("no_frame", |d| {
        d["contact_points"][5]["frame"] = "no_such_link".into()
    });
    assert!(
        said.contains("contact_points[5].frame: the robot has no frame 'no_such_link'"),
        "{said}"
    );
    let said = check_broken("bad_time", |d| d["events"][3]["t"] = (-1.0).into());
    assert!(said.contains(".json: events[3].t: event time -1"), "{said}");
    let said = check_broken("no_task", |d| {
        d["events"][4]["change"]["task"] = "foot".into()
    });
    assert!(
        said.contains("events[4].change: task 'foot' does not exist at t = 5"),
        "{said}"
    );
    let said = check_broken("no_contact_frame", |d| {
        d["events"][3]["change"]["contact"]["frame"] = "r_sol".into()
    });
    assert!(
        said.contains("events[3].change.contact.frame: unknown frame 'r_sol'"),
        "{said}"
    );
    let said = check_broken("no_stack_frame", |d| {
        d["stack"]["contacts"][0]["frame"] = "l_sol".into()
    });
    assert!(
        said.contains("stack.contacts[0].frame: unknown frame 'l_sol'"),
        "{said}"
    );
    let said = check_broken("no_sensor", |d| {
        d["metrics"]["jump_sensors"][0] = "hand".into()
    });
    assert!(
        said.contains(".json: metrics.jump_sensors[0]: 'hand' is no sensor"),
        "{said}"
    );
}

/// The README's "Your robot" commands on G1 (example-robot-data), which names no sole frame:
/// `pfc stand`, `pfc scenario new --template switch`, `pfc demo FILE` over Zenoh, which passes.
#[test]
fn the_readmes_three_commands_pass_the_switch_on_g1() {
    let urdf =
        pfc_tests::outside::example_robot_data().join("g1_description/urdf/g1_29dof_rev_1_0.urdf");
    let urdf = urdf.to_str().unwrap();
    let out = pfc(&["stand", "--robot", urdf]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = temp("g1_switch.json");
    let f = file.to_str().unwrap();
    let out = pfc(&[
        "scenario",
        "new",
        "--robot",
        urdf,
        "--template",
        "switch",
        "-o",
        f,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = pfc(&["demo", f]);
    let _ = std::fs::remove_file(&file);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("switch: PASSED (lock-step"),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
