//! Bad input, exhaustively: property tests (proptest) of every decoder, `decode::<M>` for each
//! message, on random bytes, on random JSON-like text, and on valid messages mutated (bytes
//! flipped, truncated, a field deleted or duplicated, a value replaced by a huge number, a
//! `NaN`/`Infinity` token, a value of the wrong type, an unknown field added).
//!
//! For every input: no panic; a refusal has a message that names the message kind; a message
//! that decodes re-encodes to bytes that decode to the same message and re-encode to the same
//! bytes (canonical), and holds only finite numbers. Each test prints how many inputs it tried
//! (`cargo test --release -p pfc-proto --test decode_props -- --nocapture`); the counts scale
//! with `PFC_PROPTEST_SCALE` (default 1).

use std::cell::Cell;
use std::fmt::Debug;

use pfc_proto::config::*;
use pfc_proto::messages::*;
use pfc_tests::props::runner;
use proptest::prelude::*;
use serde_json::Value;

/// Valid examples of each message, the seeds of the mutations.
fn corpus(kind: &str) -> Vec<String> {
    let v: &[&str] = match kind {
        "State" => &[
            r#"{"version":1,"seq":42,"t":0.042,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0,0.1],"v":[0.0,0.0,0.0,0.0,0.0,0.0,-0.25],"wrenches":[{"name":"l_foot","force":[0.0,0.0,152.125],"moment":[0.5,-0.0,1e-9]}]}"#,
            r#"{"version":1,"seq":1,"t":0.001,"q":[],"v":[],"wrenches":[],"stamp_us":1781000000000123}"#,
        ],
        "Torque" => &[
            r#"{"version":1,"seq":42,"t":0.042,"tau":[0.12,-3.4,1e-7],"status":"ok","clipped":0}"#,
            r#"{"version":1,"seq":43,"t":0.043,"tau":[0.0],"status":"hold","reason":"q: expected 30 values, got 29","clipped":0,"received_us":17,"stamp_us":18}"#,
        ],
        "ConfigRequest" => &[
            r#"{"version":1,"client":"pfc-cli-4711","id":1,"changes":[{"op":"set_force","contact":"r_hand","row":0,"target":20.0,"duration":1.0},{"op":"set_com","target":[0.0,0.03,0.5],"duration":1.5},{"op":"remove_contact","contact":"r_foot","duration":1.0},{"op":"set_gains","task":"com","kp":100.0,"kd":20.0,"duration":0.0}]}"#,
            r#"{"version":1,"client":"py","id":7,"changes":[{"op":"add_contact","contact":{"name":"r_hand","frame":{"link":"r_hand","offset":[0.0,0.1,0.0]},"kind":"point","normal":[0.0,1.0,0.0],"force_control":[{"row":0,"target":20.0}]},"duration":1.0,"release_task":"reach","immediate":true}],"t":2.5}"#,
            r#"{"version":1,"client":"c","id":2,"changes":[{"op":"set_stack","stack":{"contacts":[{"name":"l_foot","frame":"l_sole","kind":"surface","directions":[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]}],"tasks":[{"name":"com","type":"com","axes":"xy","target":[0.0,0.0,0.5],"kp":100.0},{"name":"hand","type":"frame","frame":"r_hand","rows":"xyz rx","position":[0.3,-0.2,0.8],"rpy":[0.0,0.0,0.1],"kp":50.0},{"name":"posture","type":"posture","joints_only":true,"target":[0.0,0.1],"kp":10.0}],"settings":{"mode":"righetti","transitions":"hard","max_torque":[40.0,60.0],"com_bounds":{"min":[-0.1,-0.1,0.3],"max":[0.1,0.1,0.7]},"max_force":100.0}}},{"op":"add_task","task":{"name":"p","type":"posture","kp":1.0},"priority":0},{"op":"remove_task","task":"hold"},{"op":"support_row","contact":"r_foot","row":2},{"op":"set_frame","task":"hand","position":[0.1,0.2,0.3],"duration":1.0},{"op":"set_posture","task":"posture","target":[0.0,0.5],"duration":2.0}]}"#,
        ],
        "ConfigReply" => &[
            r#"{"version":1,"client":"pfc-cli-4711","id":1,"accepted":true,"t":1.234,"generation":3}"#,
            r#"{"version":1,"client":"c","id":2,"accepted":false,"kind":"refused","failed_change":0,"error":"change 0 (set_force) refused: unknown contact 'r_hnd'; the previous configuration is kept","t":1.5,"generation":3}"#,
        ],
        "RunRequest" => &[
            r#"{"version":1,"sim":"s","robot":"coman23","nq":30,"nv":29}"#,
            r#"{"version":1,"sim":"s","robot":"r","nq":1,"nv":1,"stack":{"contacts":[{"name":"l_foot","frame":"l_sole","kind":"surface"}],"tasks":[]},"diagnostics_every":1,"t":0.5,"q":[0.25],"v":[0.0]}"#,
        ],
        "RunReply" => &[
            r#"{"version":1,"accepted":true,"run":3,"subscribed":true}"#,
            r#"{"version":1,"accepted":false,"error":"robot 'talos' is not 'coman23'","run":2,"subscribed":false}"#,
        ],
        "Diagnostics" => &[
            r#"{"version":1,"seq":1000,"t":1.0,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0],"tau":[1.5],"rows":[{"contact":"r_hand","row":0,"supporting":false,"direction":[0.0,1.0,0.0],"target":20.0,"measured":19.98,"held":true},{"contact":"l_foot","row":2,"supporting":true,"direction":[0.0,0.0,1.0],"predicted":151.0}],"com":[0.01,0.0,0.52],"com_target":[0.01,0.0,0.52],"tasks":[{"name":"com","error":0.0001,"rank":2}],"compute_us":21.4,"clipped":0}"#,
        ],
        "Trace" => &[
            r#"{"version":1,"seq":1000,"t":1.0,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0],"tau":[1.5],"fallback":false,"contacts":[{"name":"r_hand","point":[0.3,-0.2,0.8],"force":[0.0,-20.0,0.0],"moment":[0.0,0.0,0.0],"touching":true}],"latency_us":112.5}"#,
        ],
        "Scene" => &[
            r#"{"version":1,"scenario":"wall","robot":"coman23","nq":30,"nv":29,"control_hz":1000.0,"duration":6.0,"lock_step":true,"planes":[{"name":"ground","point":[0.0,0.0,0.0],"normal":[0.0,0.0,1.0]}]}"#,
        ],
        "Event" => &[r#"{"version":1,"t":1.0,"source":"sim","text":"set_force: accepted"}"#],
        "StatusReply" => return vec![String::from_utf8(encode(&status())).unwrap()],
        _ => unreachable!("{kind}"),
    };
    v.iter().map(|s| s.to_string()).collect()
}

/// The status of the wire-format tests, holding, with a contact breaking and settings.
fn status() -> StatusReply {
    let mut s = pfc_tests::fixtures::status_reply();
    s.health = Health::Holding;
    s.counters = Counters {
        states: 1000,
        ..Counters::default()
    };
    s.last_error = Some("state seq 5: invalid".into());
    let config = s.config.as_mut().expect("the fixture has a configuration");
    let foot = &mut config.contacts[0];
    foot.phase = PhaseView::Breaking;
    foot.rows.remove(0);
    config.settings = ControllerSettings {
        max_torque: Some(TorqueLimit::PerJoint(vec![40.0, 60.5])),
        com_bounds: Some(ComBounds {
            min: [-0.1, -0.1, 0.3],
            max: [0.1, 0.1, 0.7],
        }),
        ..ControllerSettings::default()
    };
    s
}

/// Every JSON number in `v` (a message re-encoded) is finite.
fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        _ => true,
    }
}

/// The property every input must have.
fn check<M: Message + PartialEq + Debug>(bytes: &[u8]) -> Result<(), TestCaseError> {
    match decode::<M>(bytes) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.contains(M::KIND), "'{msg}' names {}", M::KIND);
            if let DecodeError::Malformed { reason, .. } = &e {
                prop_assert!(!reason.trim().is_empty(), "an empty reason for {bytes:?}");
            }
        }
        Ok(m) => {
            let enc = encode(&m);
            let again = decode::<M>(&enc);
            prop_assert!(again.is_ok(), "re-encoded {m:?} does not decode: {again:?}");
            let again = again.unwrap();
            prop_assert_eq!(&again, &m);
            prop_assert_eq!(encode(&again), enc.clone(), "not canonical");
            let v: Value = serde_json::from_slice(&enc).unwrap();
            prop_assert!(all_finite(&v), "a non-finite number in {m:?}");
        }
    }
    Ok(())
}

/// Where a mutation applies: the `n`-th value of the document (depth first).
#[derive(Clone, Debug)]
enum Edit {
    /// Replace the value by a raw token.
    Replace(&'static str),
    /// Remove it (an object member or an array element).
    Delete,
    /// Write it twice (a duplicated field or an extra array element).
    Duplicate,
    /// Add an unknown field next to it (in objects).
    Unknown,
}

const NUMBERS: &[&str] = &[
    "NaN",
    "Infinity",
    "-Infinity",
    "1e999",
    "-1e999",
    "1e308",
    "-1.7976931348623157e308",
    "18446744073709551616",
    "18446744073709551615",
    "4294967296",
    "-1",
    "0",
    "-0.0",
    "1.5",
    "5e-324",
    "1e-400",
    "123456789012345678901234567890",
];
const WRONG_TYPES: &[&str] = &[
    "null",
    "true",
    "\"x\"",
    "\"\"",
    "[]",
    "{}",
    "[1,2,3]",
    "[[0.0,1.0]]",
    "{\"op\":\"set_force\"}",
    "\"ok\"",
    "\"surface\"",
];

/// Writes `v` as JSON, applying `edit` to the `target`-th value (counting with `at`).
fn write(v: &Value, target: usize, edit: &Edit, at: &mut usize, out: &mut String) {
    let me = *at;
    *at += 1;
    if me == target {
        if let Edit::Replace(tok) = edit {
            out.push_str(tok);
            return;
        }
    }
    match v {
        Value::Object(o) => {
            out.push('{');
            let mut first = true;
            for (k, x) in o {
                let child = *at;
                let mut piece = String::new();
                piece.push_str(&serde_json::to_string(k).unwrap());
                piece.push(':');
                write(x, target, edit, at, &mut piece);
                let times = match edit {
                    _ if child != target => 1,
                    Edit::Delete => 0,
                    Edit::Duplicate => 2,
                    _ => 1,
                };
                for _ in 0..times {
                    if !first {
                        out.push(',');
                    }
                    first = false;
                    out.push_str(&piece);
                }
                if child == target && matches!(edit, Edit::Unknown) {
                    if !first {
                        out.push(',');
                    }
                    first = false;
                    out.push_str("\"unknown_field\":1");
                }
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            let mut first = true;
            for x in a {
                let child = *at;
                let mut piece = String::new();
                write(x, target, edit, at, &mut piece);
                let times = match edit {
                    _ if child != target => 1,
                    Edit::Delete => 0,
                    Edit::Duplicate => 2,
                    _ => 1,
                };
                for _ in 0..times {
                    if !first {
                        out.push(',');
                    }
                    first = false;
                    out.push_str(&piece);
                }
            }
            out.push(']');
        }
        other => out.push_str(&serde_json::to_string(other).unwrap()),
    }
}

fn count_values(v: &Value) -> usize {
    1 + match v {
        Value::Object(o) => o.values().map(count_values).sum(),
        Value::Array(a) => a.iter().map(count_values).sum(),
        _ => 0,
    }
}

/// One mutation of a corpus document.
#[derive(Clone, Debug)]
enum Mutation {
    Structural(usize, Edit),
    Number(usize, &'static str),
    FlipByte(usize, u8),
    Truncate(usize),
    /// Several edits at once: the output of one is parsed again for the next when it still
    /// parses.
    Chain(Vec<Mutation>),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        3 => prop::sample::select(WRONG_TYPES).prop_map(Edit::Replace),
        2 => Just(Edit::Delete),
        2 => Just(Edit::Duplicate),
        1 => Just(Edit::Unknown),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let leaf = prop_oneof![
        4 => (any::<usize>(), edit()).prop_map(|(n, e)| Mutation::Structural(n, e)),
        4 => (any::<usize>(), prop::sample::select(NUMBERS)).prop_map(|(n, t)| Mutation::Number(n, t)),
        2 => (any::<usize>(), any::<u8>()).prop_map(|(n, b)| Mutation::FlipByte(n, b)),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ];
    prop_oneof![
        3 => leaf.clone(),
        1 => prop::collection::vec(leaf, 2..5).prop_map(Mutation::Chain),
    ]
}

/// The numbers of a document, by their index among all its values.
fn number_slots(v: &Value, at: &mut usize, out: &mut Vec<usize>) {
    if v.is_number() {
        out.push(*at);
    }
    *at += 1;
    match v {
        Value::Object(o) => o.values().for_each(|x| number_slots(x, at, out)),
        Value::Array(a) => a.iter().for_each(|x| number_slots(x, at, out)),
        _ => {}
    }
}

fn apply(doc: &[u8], m: &Mutation) -> Vec<u8> {
    let parsed = serde_json::from_slice::<Value>(doc).ok();
    match (m, parsed) {
        (Mutation::Structural(n, e), Some(v)) => {
            let mut out = String::new();
            write(&v, n % count_values(&v), e, &mut 0, &mut out);
            out.into_bytes()
        }
        (Mutation::Number(n, tok), Some(v)) => {
            let mut slots = Vec::new();
            number_slots(&v, &mut 0, &mut slots);
            if slots.is_empty() {
                return doc.to_vec();
            }
            let mut out = String::new();
            write(
                &v,
                slots[n % slots.len()],
                &Edit::Replace(tok),
                &mut 0,
                &mut out,
            );
            out.into_bytes()
        }
        (Mutation::FlipByte(n, b), _) if !doc.is_empty() => {
            let mut d = doc.to_vec();
            let i = n % d.len();
            d[i] = *b;
            d
        }
        (Mutation::Truncate(n), _) => doc[..n % (doc.len() + 1)].to_vec(),
        (Mutation::Chain(ms), _) => ms.iter().fold(doc.to_vec(), |d, m| apply(&d, m)),
        _ => doc.to_vec(),
    }
}

/// Runs the three families of inputs on `decode::<M>`; returns the number of inputs tried.
fn fuzz<M: Message + PartialEq + Debug>(kind: &str) -> u64 {
    assert_eq!(M::KIND, kind);
    // The seeds in their canonical form (a stack's settings are written out in full).
    let docs: Vec<String> = corpus(kind)
        .iter()
        .map(|d| {
            let m = decode::<M>(d.as_bytes()).unwrap_or_else(|e| panic!("corpus {kind}: {e}"));
            String::from_utf8(encode(&m)).unwrap()
        })
        .collect();
    let tried = Cell::new(0u64);
    let count = |bytes: &[u8]| {
        tried.set(tried.get() + 1);
        check::<M>(bytes)
    };
    // Random bytes.
    runner(3000)
        .run(&prop::collection::vec(any::<u8>(), 0..300), |b| count(&b))
        .unwrap();
    // Random JSON-like text: the parser goes deeper than with random bytes.
    let json_char =
        prop::sample::select(br#"{}[]",:0123456789.-+eE truefalsnul\abcdefxyz_"#.to_vec());
    runner(3000)
        .run(&prop::collection::vec(json_char, 0..200), |b| count(&b))
        .unwrap();
    // Valid messages, mutated.
    runner(24000)
        .run(
            &(prop::sample::select(docs.clone()), mutation()),
            |(doc, m)| count(&apply(doc.as_bytes(), &m)),
        )
        .unwrap();
    println!(
        "decode::<{kind}>: {} inputs, no panic, every refusal explained",
        tried.get()
    );
    tried.get()
}

#[test]
fn state() {
    fuzz::<State>("State");
}
#[test]
fn torque() {
    fuzz::<Torque>("Torque");
}
#[test]
fn config_request() {
    fuzz::<ConfigRequest>("ConfigRequest");
}
#[test]
fn config_reply() {
    fuzz::<ConfigReply>("ConfigReply");
}
#[test]
fn status_reply() {
    fuzz::<StatusReply>("StatusReply");
}
#[test]
fn diagnostics() {
    fuzz::<Diagnostics>("Diagnostics");
}
#[test]
fn run_request() {
    fuzz::<RunRequest>("RunRequest");
}
#[test]
fn run_reply() {
    fuzz::<RunReply>("RunReply");
}
#[test]
fn trace() {
    fuzz::<Trace>("Trace");
}
#[test]
fn scene() {
    fuzz::<Scene>("Scene");
}
#[test]
fn event() {
    fuzz::<Event>("Event");
}

/// The mutations do what they say (so the counts above are of the inputs described).
#[test]
fn mutations_are_what_they_say() {
    let doc = br#"{"a":1,"b":[2.5,true]}"#;
    let m = |m: Mutation| String::from_utf8(apply(doc, &m)).unwrap();
    // Values in order: 0 the object, 1 "a", 2 "b", 3 2.5, 4 true.
    assert_eq!(
        m(Mutation::Structural(1, Edit::Delete)),
        r#"{"b":[2.5,true]}"#
    );
    assert_eq!(
        m(Mutation::Structural(1, Edit::Duplicate)),
        r#"{"a":1,"a":1,"b":[2.5,true]}"#
    );
    assert_eq!(
        m(Mutation::Structural(3, Edit::Replace("null"))),
        r#"{"a":1,"b":[null,true]}"#
    );
    assert_eq!(
        m(Mutation::Structural(2, Edit::Unknown)),
        r#"{"a":1,"b":[2.5,true],"unknown_field":1}"#
    );
    assert_eq!(m(Mutation::Number(1, "NaN")), r#"{"a":1,"b":[NaN,true]}"#);
    assert_eq!(m(Mutation::Truncate(5)), r#"{"a":"#);
    // The decoder refuses each kind.
    for bad in [
        r#"{"version":1,"accepted":true,"run":3,"subscribed":true,"subscribed":true}"#,
        r#"{"version":1,"accepted":true,"run":NaN,"subscribed":true}"#,
        r#"{"version":1,"accepted":true,"run":1e999,"subscribed":true}"#,
        r#"{"version":1,"accepted":"yes","run":3,"subscribed":true}"#,
        r#"{"version":1,"accepted":true,"subscribed":true}"#,
        r#"{"version":1,"accepted":true,"run":3,"subscribed":true,"unknown_field":1}"#,
    ] {
        let e = decode::<RunReply>(bad.as_bytes()).unwrap_err();
        assert!(e.to_string().contains("RunReply"), "{e}");
    }
}
