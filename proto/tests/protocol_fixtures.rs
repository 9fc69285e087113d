//! Frozen fixtures of every message of every published protocol version
//! (`proto/tests/fixtures/v<N>/<Message>.jsonl`, one canonical message a line).
//!
//! Each published version's files are written once, by `freeze_current_version` when the
//! version is published, and never again: they are what peers of that version send and
//! expect. Today's decoder must read every one of them, and a message decoded from one
//! must re-encode to the same bytes, so that today's service answers a peer of an older
//! version in exactly that version's form (docs/protocol.md, "Versions and compatibility").

use std::path::{Path, PathBuf};

use pfc_proto::messages::*;

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// The sample messages of the current version, as JSON (canonicalised by a decode and an
/// encode when frozen), by message kind.
fn samples() -> Vec<(&'static str, Vec<String>)> {
    let v = PROTOCOL_VERSION;
    let status = String::from_utf8(encode(&pfc_tests::fixtures::status_reply())).unwrap();
    let cert = r#"{"force_error":1.5e-12,"dynamics_residual":3.1e-13,"constraint_residual":2.2e-14,"base_rank":6,"qp":"optimal","qp_iterations":2,"qp_active":2,"violation":0.0,"contacts":[{"contact":"l_foot","normal_force":152.0,"friction_margin":121.6,"cop_margin":0.031},{"contact":"r_hand","normal_force":20.0,"friction_margin":16.0}]}"#;
    let contact = r#"{"name":"r_hand","frame":{"link":"r_wrist","offset":[0.0,-0.05,0.0]},"kind":"point","normal":[0.0,1.0,0.0],"force_control":[{"row":0,"target":20.0}],"force_gains":{"kp":0.2,"ki":100.0},"limits":{"friction":0.5,"friction_faces":8,"min_normal_force":1.0}}"#;
    let foot = r#"{"name":"l_foot","frame":"l_sole","kind":"surface","limits":{"friction":0.8,"friction_faces":4,"min_normal_force":0.0,"sole":{"x":[-0.05,0.1],"y":[-0.04,0.04]}}}"#;
    let stack = format!(
        r#"{{"contacts":[{foot}],"tasks":[{{"name":"com","type":"com","axes":"xy","kp":100.0}},{{"name":"posture","type":"posture","kp":10.0,"kd":6.0}}]}}"#
    );
    let changes = [
        r#"{"op":"set_force","contact":"r_hand","row":0,"target":20.0,"duration":1.0}"#.to_string(),
        r#"{"op":"set_force_gains","contact":"r_hand","gains":{"kp":0.2,"ki":100.0}}"#.to_string(),
        r#"{"op":"support_row","contact":"r_foot","row":2}"#.to_string(),
        r#"{"op":"set_com","target":[0.0,0.03,0.5],"duration":1.5}"#.to_string(),
        r#"{"op":"set_frame","task":"r_hand_reach","position":[0.3,-0.2,0.8],"rpy":[0.0,0.0,0.1],"duration":2.0}"#.to_string(),
        r#"{"op":"set_posture","task":"posture","target":[0.0,0.1],"duration":1.0}"#.to_string(),
        r#"{"op":"set_gains","task":"com","kp":150.0,"kd":25.0,"duration":0.5}"#.to_string(),
        format!(r#"{{"op":"add_contact","contact":{contact},"duration":1.0,"release_task":"r_hand_reach","immediate":false}}"#),
        r#"{"op":"remove_contact","contact":"r_foot","duration":1.0}"#.to_string(),
        r#"{"op":"add_task","task":{"name":"r_hand_reach","type":"frame","frame":"r_hand","rows":"xyz","position":[0.3,-0.2,0.8],"kp":50.0},"priority":1}"#.to_string(),
        r#"{"op":"remove_task","task":"r_hand_reach"}"#.to_string(),
        format!(r#"{{"op":"set_stack","stack":{stack}}}"#),
    ];
    let config_requests = changes
        .iter()
        .enumerate()
        .map(|(id, c)| {
            format!(r#"{{"version":{v},"client":"pfc-cli-4711","id":{id},"changes":[{c}],"t":1.5,"token":7}}"#)
        })
        .collect();
    vec![
        (
            "State",
            vec![
                format!(
                    r#"{{"version":{v},"seq":42,"t":0.042,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0,0.1],"v":[0.0,0.0,0.0,0.0,0.0,0.0,-0.25],"wrenches":[{{"name":"l_foot","force":[0.0,0.0,152.125],"moment":[0.5,-0.0,1e-9]}}]}}"#
                ),
                format!(
                    r#"{{"version":{v},"seq":43,"t":0.043,"q":[0.0],"v":[],"wrenches":[],"stamp_us":1781340000123456,"token":9062391752713400411}}"#
                ),
            ],
        ),
        (
            "Torque",
            vec![
                format!(
                    r#"{{"version":{v},"seq":42,"t":0.042,"tau":[0.12,-3.4,1e-7],"status":"ok","clipped":0,"received_us":1781340000123502,"stamp_us":1781340000123531,"certificate":{cert},"token":9062391752713400411}}"#
                ),
                format!(
                    r#"{{"version":{v},"seq":41,"t":0.041,"tau":[0.12,-3.4,1e-7],"status":"ok","clipped":0}}"#
                ),
                format!(
                    r#"{{"version":{v},"seq":43,"t":0.043,"tau":[0.0],"status":"hold","reason":"invalid state: q: expected 30 values, got 29","clipped":0}}"#
                ),
            ],
        ),
        ("ConfigRequest", config_requests),
        (
            "ConfigReply",
            vec![
                format!(
                    r#"{{"version":{v},"client":"pfc-cli-4711","id":1,"accepted":true,"t":1.234,"generation":3}}"#
                ),
                format!(
                    r#"{{"version":{v},"client":"c","id":2,"accepted":false,"kind":"refused","failed_change":0,"error":"change 0 (set_force) refused: unknown contact 'r_hnd'; the previous configuration is kept","t":1.5,"generation":3}}"#
                ),
                format!(
                    r#"{{"version":{v},"accepted":false,"kind":"malformed","error":"x","generation":0}}"#
                ),
            ],
        ),
        ("StatusReply", vec![status]),
        ("StatusRequest", vec![format!(r#"{{"version":{v}}}"#)]),
        (
            "Diagnostics",
            vec![format!(
                r#"{{"version":{v},"seq":1000,"t":1.0,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0],"tau":[1.5],"rows":[{{"contact":"r_hand","row":0,"supporting":false,"direction":[0.0,1.0,0.0],"target":20.0,"correction":0.02,"measured":19.98,"held":true}},{{"contact":"l_foot","row":2,"supporting":true,"direction":[0.0,0.0,1.0],"predicted":151.0}}],"com":[0.01,0.0,0.52],"com_target":[0.01,0.0,0.52],"tasks":[{{"name":"com","error":0.0001,"rank":2}}],"compute_us":21.4,"clipped":1,"clipped_joints":[3],"feedback_missing":1,"certificate":{cert}}}"#
            )],
        ),
        (
            "RunRequest",
            vec![
                format!(
                    r#"{{"version":{v},"sim":"pfc-sim-4711","robot":"coman23","nq":8,"nv":7,"stack":{stack},"diagnostics_every":1,"t":0.5,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0,0.1],"v":[0.0,0.0,0.0,0.0,0.0,0.0,0.0]}}"#
                ),
                format!(r#"{{"version":{v},"sim":"s","robot":"coman23","nq":30,"nv":29}}"#),
            ],
        ),
        (
            "RunReply",
            vec![
                format!(
                    r#"{{"version":{v},"accepted":true,"run":1,"subscribed":true,"token":9062391752713400411}}"#
                ),
                format!(r#"{{"version":{v},"accepted":true,"run":3,"subscribed":true}}"#),
                format!(
                    r#"{{"version":{v},"accepted":false,"error":"robot 'talos' (nq 39, nv 38) is not this service's 'coman23' (nq 30, nv 29); the current run goes on","run":1,"subscribed":false}}"#
                ),
            ],
        ),
        (
            "Trace",
            vec![format!(
                r#"{{"version":{v},"seq":1000,"t":1.0,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0],"tau":[1.5],"fallback":false,"contacts":[{{"name":"r_hand","point":[0.3,-0.2,0.8],"force":[0.0,-20.0,0.0],"moment":[0.0,0.0,0.0],"touching":true}}],"latency_us":112.5}}"#
            )],
        ),
        (
            "Scene",
            vec![format!(
                r#"{{"version":{v},"scenario":"wall","robot":"coman23","nq":30,"nv":29,"control_hz":1000.0,"duration":11.0,"lock_step":true,"planes":[{{"name":"ground","point":[0.0,0.0,0.0],"normal":[0.0,0.0,1.0]}}]}}"#
            )],
        ),
        (
            "Event",
            vec![format!(
                r#"{{"version":{v},"t":1.0,"source":"pfc-sim-4711","text":"set_force: accepted"}}"#
            )],
        ),
    ]
}

/// Decodes `json` as the message `kind` and re-encodes it (its version and bytes).
fn reencode(kind: &str, json: &str) -> Result<(u32, Vec<u8>), DecodeError> {
    convert(kind, json, None)
}

/// `json` decoded as `kind` and written in `version`.
fn write_as(kind: &str, json: &str, version: u32) -> String {
    let (_, bytes) = convert(kind, json, Some(version)).unwrap();
    String::from_utf8(bytes).unwrap()
}

/// Decodes `json` as the message `kind`, sets its version when given, and encodes it.
fn convert(kind: &str, json: &str, version: Option<u32>) -> Result<(u32, Vec<u8>), DecodeError> {
    fn go<M: Message>(json: &str, version: Option<u32>) -> Result<(u32, Vec<u8>), DecodeError> {
        let mut m: M = decode(json.as_bytes())?;
        if let Some(v) = version {
            m.set_version(v);
        }
        Ok((m.version(), encode(&m)))
    }
    match kind {
        "State" => go::<State>(json, version),
        "Torque" => go::<Torque>(json, version),
        "ConfigRequest" => go::<ConfigRequest>(json, version),
        "ConfigReply" => go::<ConfigReply>(json, version),
        "StatusReply" => go::<StatusReply>(json, version),
        "StatusRequest" => go::<StatusRequest>(json, version),
        "Diagnostics" => go::<Diagnostics>(json, version),
        "RunRequest" => go::<RunRequest>(json, version),
        "RunReply" => go::<RunReply>(json, version),
        "Trace" => go::<Trace>(json, version),
        "Scene" => go::<Scene>(json, version),
        "Event" => go::<Event>(json, version),
        other => panic!("no message kind '{other}'"),
    }
}

/// The fixture files of a published version, by message kind.
fn fixtures_of(version: u32) -> Vec<(String, Vec<String>)> {
    let dir = fixtures_dir().join(format!("v{version}"));
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let kind = path.file_stem().unwrap().to_str().unwrap().to_string();
            let text = std::fs::read_to_string(&path).unwrap();
            (kind, text.lines().map(str::to_string).collect())
        })
        .collect()
}

/// Every fixture of every published version decodes today, keeps its version, and
/// re-encodes to its own bytes.
#[test]
fn every_published_version_decodes() {
    let mut messages = 0;
    for version in OLDEST_VERSION..=PROTOCOL_VERSION {
        let fixtures = fixtures_of(version);
        assert!(fixtures.len() >= 11, "v{version}: {} kinds", fixtures.len());
        for (kind, lines) in fixtures {
            for (k, line) in lines.iter().enumerate() {
                let at = format!("v{version}/{kind}.jsonl:{}", k + 1);
                let (got, bytes) = reencode(&kind, line).unwrap_or_else(|e| panic!("{at}: {e}"));
                assert_eq!(got, version, "{at}");
                assert_eq!(
                    std::str::from_utf8(&bytes).unwrap(),
                    line,
                    "{at}: re-encoded differently"
                );
                messages += 1;
            }
        }
    }
    assert!(messages >= 61, "{messages} messages");
}

/// Every key path of a JSON value (`changes[].contact.limits.sole.x`).
fn key_paths(v: &serde_json::Value, at: &str, out: &mut std::collections::BTreeSet<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, v) in m {
                let p = format!("{at}.{k}");
                out.insert(p.clone());
                key_paths(v, &p, out);
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|v| key_paths(v, &format!("{at}[]"), out)),
        _ => {}
    }
}

/// A message of today written in an older version (`set_version`) has only fields that
/// version's peers know (those its frozen fixtures have), and is refused with a newer field.
#[test]
fn older_versions_get_only_their_fields() {
    for version in OLDEST_VERSION..PROTOCOL_VERSION {
        let fixtures: std::collections::HashMap<_, _> = fixtures_of(version).into_iter().collect();
        for (kind, jsons) in samples() {
            let Some(old) = fixtures.get(kind) else {
                continue; // a message the older version has not: never sent to its peers
            };
            let mut known = std::collections::BTreeSet::new();
            for line in old {
                key_paths(&serde_json::from_str(line).unwrap(), "", &mut known);
            }
            for json in &jsons {
                let written = write_as(kind, json, version);
                let mut paths = std::collections::BTreeSet::new();
                key_paths(&serde_json::from_str(&written).unwrap(), "", &mut paths);
                let unknown: Vec<_> = paths.difference(&known).collect();
                assert!(
                    unknown.is_empty(),
                    "{kind} in v{version}: {unknown:?} in {written}"
                );
                assert_eq!(reencode(kind, &written).unwrap().0, version);
            }
        }
    }
    // A version 1 torque with version 2's token is refused, naming the field.
    let e = decode::<Torque>(
        br#"{"version":1,"seq":1,"t":0.0,"tau":[],"status":"ok","clipped":0,"token":5}"#,
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "malformed Torque: field `token` is not in protocol version 1: send version 2, or leave it out"
    );
}

/// The current version's fixtures are today's samples: a change to a message's fields
/// without a new version fails here.
#[test]
fn current_version_is_frozen() {
    let dir = fixtures_dir().join(format!("v{PROTOCOL_VERSION}"));
    for (kind, jsons) in samples() {
        let path = dir.join(format!("{kind}.jsonl"));
        let frozen = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!("{}: {e} (run freeze_current_version once)", path.display())
        });
        let now: Vec<String> = jsons
            .iter()
            .map(|j| {
                let (_, b) = reencode(kind, j).unwrap_or_else(|e| panic!("{kind}: {e}\n{j}"));
                String::from_utf8(b).unwrap()
            })
            .collect();
        assert_eq!(
            frozen.lines().collect::<Vec<_>>(),
            now,
            "{kind}: the encoding changed within version {PROTOCOL_VERSION}: publish a new version"
        );
    }
}

/// Writes the current version's fixtures, once, when the version is published
/// (`cargo test --release -p pfc-proto --test protocol_fixtures -- --ignored`).
#[test]
#[ignore = "writes the current version's fixtures; run once when a version is published"]
fn freeze_current_version() {
    let dir = fixtures_dir().join(format!("v{PROTOCOL_VERSION}"));
    assert!(
        !dir.exists(),
        "{} exists: a published version's fixtures are frozen",
        dir.display()
    );
    std::fs::create_dir_all(&dir).unwrap();
    for (kind, jsons) in samples() {
        let mut out = String::new();
        for j in jsons {
            let (_, b) = reencode(kind, &j).unwrap_or_else(|e| panic!("{kind}: {e}\n{j}"));
            out.push_str(std::str::from_utf8(&b).unwrap());
            out.push('\n');
        }
        std::fs::write(dir.join(format!("{kind}.jsonl")), out).unwrap();
    }
}
