//! Wire-format tests: canonical JSON round trips, version checks, unknown fields, NaN.

use pfc_proto::config::*;
use pfc_proto::messages::*;
use pfc_proto::ContactWrench;

/// Decodes `json` as `M`, re-encodes it, and checks the bytes are the same.
fn round_trip<M: Message + PartialEq + std::fmt::Debug>(json: &str) -> M {
    let m: M = decode(json.as_bytes()).unwrap_or_else(|e| panic!("{e}\n{json}"));
    let again = encode(&m);
    assert_eq!(std::str::from_utf8(&again).unwrap(), json);
    assert_eq!(decode::<M>(&again).unwrap(), m);
    m
}

const STATE: &str = r#"{"version":1,"seq":42,"t":0.042,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0,0.1],"v":[0.0,0.0,0.0,0.0,0.0,0.0,-0.25],"wrenches":[{"name":"l_foot","force":[0.0,0.0,152.125],"moment":[0.5,-0.0,1e-9]}]}"#;

#[test]
fn state_round_trip() {
    let s: State = round_trip(STATE);
    assert_eq!(s.seq, 42);
    assert_eq!(s.wrenches[0].force[2], 152.125);
}

#[test]
fn torque_round_trip() {
    round_trip::<Torque>(
        r#"{"version":1,"seq":42,"t":0.042,"tau":[0.12,-3.4,1e-7],"status":"ok","clipped":0}"#,
    );
    let hold: Torque = round_trip(
        r#"{"version":1,"seq":43,"t":0.043,"tau":[0.0],"status":"hold","reason":"q: expected 30 values, got 29","clipped":0}"#,
    );
    assert_eq!(hold.status, TorqueStatus::Hold);
}

#[test]
fn config_request_round_trip() {
    let r: ConfigRequest = round_trip(
        r#"{"version":1,"client":"pfc-cli-4711","id":1,"changes":[{"op":"set_force","contact":"r_hand","row":0,"target":20.0,"duration":1.0},{"op":"set_com","target":[0.0,0.03,0.5],"duration":1.5},{"op":"remove_contact","contact":"r_foot","duration":1.0},{"op":"set_gains","task":"com","kp":100.0,"duration":0.0}]}"#,
    );
    assert_eq!(r.changes.len(), 4);
    let add: ConfigRequest = round_trip(
        r#"{"version":1,"client":"py","id":7,"changes":[{"op":"add_contact","contact":{"name":"r_hand","frame":"r_hand","kind":"point","normal":[0.0,1.0,0.0],"force_control":[{"row":0,"target":20.0}]},"duration":1.0,"immediate":false}]}"#,
    );
    assert!(matches!(add.changes[0], ConfigChange::AddContact { .. }));
    let at: ConfigRequest = round_trip(
        r#"{"version":1,"client":"sim","id":3,"changes":[{"op":"remove_task","task":"hold"}],"t":2.5}"#,
    );
    assert_eq!(at.t, Some(2.5));
}

#[test]
fn task_axes_are_typed_at_decode() {
    // The canonical forms go through byte for byte.
    let r: ConfigRequest = round_trip(
        r#"{"version":1,"client":"c","id":1,"changes":[{"op":"add_task","task":{"name":"a","type":"com","axes":"xy","kp":1.0}},{"op":"add_task","task":{"name":"b","type":"com","axes":"xyz","kp":1.0}},{"op":"add_task","task":{"name":"c","type":"com","axes":"z","target":[0.0,0.0,0.5],"kp":1.0},"priority":0}]}"#,
    );
    let masks: Vec<[bool; 3]> = r
        .changes
        .iter()
        .map(|c| match c {
            ConfigChange::AddTask {
                task:
                    TaskConfig {
                        kind: TaskKind::Com { axes, .. },
                        ..
                    },
                ..
            } => axes.mask(),
            c => panic!("{c:?}"),
        })
        .collect();
    assert_eq!(
        masks,
        [[true, true, false], [true; 3], [false, false, true]]
    );
    // Any order and separators read as the same axes, written canonically.
    let task = |axes: &str| format!(r#"{{"name":"com","type":"com","axes":"{axes}","kp":1.0}}"#);
    let read = |axes: &str| serde_json::from_str::<TaskConfig>(&task(axes));
    let spaced = read("y, x").unwrap();
    assert_eq!(spaced, read("xy").unwrap());
    assert_eq!(serde_json::to_string(&spaced).unwrap(), task("xy"));
    // A stray character or no axis at all is refused when the request is read, saying so.
    for (bad, why) in [
        ("xw", "invalid axes 'xw': 'w' is not an axis"),
        ("q", "invalid axes 'q': 'q' is not an axis"),
        ("", "invalid axes '': no axis selected"),
        (" , ", "invalid axes ' , ': no axis selected"),
    ] {
        let e = read(bad).unwrap_err().to_string();
        assert!(e.starts_with(why), "{bad:?}: {e}");
        assert!(e.contains(r#"use a subset of "xyz""#), "{e}");
        let json = format!(
            r#"{{"version":1,"client":"c","id":1,"changes":[{{"op":"add_task","task":{}}}]}}"#,
            task(bad)
        );
        let e = decode::<ConfigRequest>(json.as_bytes()).unwrap_err();
        assert!(
            matches!(&e, DecodeError::Malformed { kind: "ConfigRequest", reason } if reason.contains(why)),
            "{e}"
        );
    }
    assert_eq!("xy".parse::<Axes>().unwrap().mask(), [true, true, false]);
    assert!("xw".parse::<Axes>().is_err() && "".parse::<Axes>().is_err());
    assert_eq!(Axes::from_mask([false; 3]), None);
}

#[test]
fn config_reply_round_trip() {
    round_trip::<ConfigReply>(
        r#"{"version":1,"client":"pfc-cli-4711","id":1,"accepted":true,"t":1.234,"generation":3}"#,
    );
    let r: ConfigReply = round_trip(
        r#"{"version":1,"client":"c","id":2,"accepted":false,"kind":"refused","failed_change":0,"error":"change 0 (set_force) refused: unknown contact 'r_hnd'; the previous configuration is kept","t":1.5,"generation":3}"#,
    );
    assert_eq!(r.kind, Some(RejectKind::Refused));
    round_trip::<ConfigReply>(
        r#"{"version":1,"accepted":false,"kind":"malformed","error":"x","generation":0}"#,
    );
}

#[test]
fn status_round_trip() {
    let s = pfc_tests::fixtures::status_reply();
    let json = String::from_utf8(encode(&s)).unwrap();
    let back: StatusReply = round_trip(&json);
    assert_eq!(back, s);
    assert!(json.contains(r#""health":"ok""#), "{json}");
    assert!(json.contains(r#""mode":"partial_force""#), "{json}");
}

#[test]
fn diagnostics_round_trip() {
    let d: Diagnostics = round_trip(
        r#"{"version":1,"seq":1000,"t":1.0,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0],"tau":[1.5],"rows":[{"contact":"r_hand","row":0,"supporting":false,"direction":[0.0,1.0,0.0],"target":20.0,"measured":19.98},{"contact":"l_foot","row":2,"supporting":true,"direction":[0.0,0.0,1.0],"predicted":151.0}],"com":[0.01,0.0,0.52],"com_target":[0.01,0.0,0.52],"tasks":[{"name":"com","error":0.0001,"rank":2}],"compute_us":21.4,"clipped":0}"#,
    );
    assert_eq!(d.rows[1].measured, None);
    assert!(!d.rows[0].held);
    let held: Diagnostics = round_trip(
        r#"{"version":1,"seq":1,"t":1.0,"q":[],"tau":[],"rows":[{"contact":"r_hand","row":0,"supporting":false,"direction":[0.0,1.0,0.0],"target":20.0,"measured":19.98,"held":true}],"com":[0.0,0.0,0.5],"tasks":[],"compute_us":20.0,"clipped":0}"#,
    );
    assert!(held.rows[0].held);
}

#[test]
fn stamps_round_trip() {
    let s: State = round_trip(
        r#"{"version":1,"seq":1,"t":0.001,"q":[],"v":[],"wrenches":[],"stamp_us":1781000000000123}"#,
    );
    assert_eq!(s.stamp_us, Some(1_781_000_000_000_123));
    let t: Torque = round_trip(
        r#"{"version":1,"seq":1,"t":0.001,"tau":[],"status":"ok","clipped":0,"received_us":1781000000000150,"stamp_us":1781000000000170}"#,
    );
    assert_eq!(t.stamp_us.unwrap() - t.received_us.unwrap(), 20);
}

#[test]
fn run_messages_round_trip() {
    // The stack's settings are written out in full when encoded: decode, re-encode, decode.
    let r: RunRequest = decode(
        br#"{"version":1,"sim":"pfc-sim-1","robot":"coman23","nq":30,"nv":29,"stack":{"contacts":[{"name":"l_foot","frame":"l_sole","kind":"surface"}],"tasks":[]},"diagnostics_every":1}"#,
    )
    .unwrap();
    assert_eq!(decode::<RunRequest>(&encode(&r)).unwrap(), r);
    assert_eq!(r.stack.unwrap().contacts[0].name, "l_foot");
    round_trip::<RunRequest>(r#"{"version":1,"sim":"s","robot":"coman23","nq":30,"nv":29}"#);
    round_trip::<RunRequest>(
        r#"{"version":1,"sim":"s","robot":"r","nq":1,"nv":1,"t":0.5,"q":[0.25],"v":[0.0]}"#,
    );
    round_trip::<RunReply>(r#"{"version":1,"accepted":true,"run":3,"subscribed":true}"#);
    let no: RunReply = round_trip(
        r#"{"version":1,"accepted":false,"error":"robot 'talos' is not 'coman23'","run":2,"subscribed":false}"#,
    );
    assert!(!no.accepted);
}

#[test]
fn sim_messages_round_trip() {
    let t: Trace = round_trip(
        r#"{"version":1,"seq":1000,"t":1.0,"q":[0.0,0.0,0.5,0.0,0.0,0.0,1.0],"tau":[1.5],"fallback":false,"contacts":[{"name":"r_hand","point":[0.3,-0.2,0.8],"force":[0.0,-20.0,0.0],"moment":[0.0,0.0,0.0],"touching":true}],"latency_us":112.5}"#,
    );
    assert_eq!(t.contacts[0].force[1], -20.0);
    round_trip::<Scene>(
        r#"{"version":1,"scenario":"wall","robot":"coman23","nq":30,"nv":29,"control_hz":1000.0,"duration":6.0,"lock_step":true,"planes":[{"name":"ground","point":[0.0,0.0,0.0],"normal":[0.0,0.0,1.0]}]}"#,
    );
    round_trip::<Event>(r#"{"version":1,"t":1.0,"source":"sim","text":"set_force: accepted"}"#);
}

#[test]
fn built_messages_round_trip() {
    let s = State {
        version: PROTOCOL_VERSION,
        seq: u64::MAX,
        t: 1.0 / 3.0,
        q: vec![std::f64::consts::PI, -0.0, 1e-300, 1e300],
        v: vec![],
        wrenches: vec![ContactWrench {
            name: "ü\"quoted\"".into(),
            force: [0.1, 0.2, 0.3],
            moment: [0.0; 3],
        }],
        stamp_us: Some(1_781_000_000_000_000),
        token: Some(u64::MAX),
    };
    let json = String::from_utf8(encode(&s)).unwrap();
    assert_eq!(round_trip::<State>(&json), s);
}

#[test]
fn unknown_version_is_rejected() {
    let v9 = STATE.replace(r#""version":1"#, r#""version":9"#);
    let e = decode::<State>(v9.as_bytes()).unwrap_err();
    assert_eq!(
        e,
        DecodeError::Version {
            kind: "State",
            got: 9,
        }
    );
    assert_eq!(
        e.to_string(),
        "unsupported protocol version 9 in State: this side speaks versions 1 to 2"
    );
    let v0 = STATE.replace(r#""version":1"#, r#""version":0"#);
    assert!(matches!(
        decode::<State>(v0.as_bytes()),
        Err(DecodeError::Version { got: 0, .. })
    ));
    // A future version with other fields still says "version", not "unknown field".
    let e = decode::<ConfigRequest>(br#"{"version":3,"who":"x","ops":[]}"#).unwrap_err();
    assert!(matches!(e, DecodeError::Version { got: 3, .. }), "{e}");
    // No version at all is malformed.
    let e =
        decode::<Torque>(br#"{"seq":1,"t":0.0,"tau":[],"status":"ok","clipped":0}"#).unwrap_err();
    assert!(e.to_string().contains("missing field `version`"), "{e}");
}

#[test]
fn unknown_fields_are_rejected() {
    let extra = STATE.replace(r#""seq":42"#, r#""seq":42,"sequence":42"#);
    let e = decode::<State>(extra.as_bytes()).unwrap_err();
    assert!(
        matches!(e, DecodeError::Malformed { kind: "State", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("unknown field `sequence`"), "{e}");
    // In a nested change too: a misspelt target must not be ignored.
    let e = decode::<ConfigRequest>(
        br#"{"version":1,"client":"c","id":1,"changes":[{"op":"set_force","contact":"r_hand","row":0,"targt":20.0,"duration":1.0}]}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("targt"), "{e}");
}

#[test]
fn nan_and_garbage_are_malformed() {
    for bad in [
        STATE.replace("0.042", "NaN"),
        STATE.replace("0.042", "1e999"),
        STATE.replace("0.042", "Infinity"),
        STATE.replace("0.042", "null"),
        "not json".to_string(),
        String::new(),
        "[]".to_string(),
        STATE[..STATE.len() - 1].to_string(),
    ] {
        let e = decode::<State>(bad.as_bytes()).unwrap_err();
        assert!(e.to_string().starts_with("malformed State: "), "{bad}: {e}");
    }
    let e = decode::<State>(&[0xff, 0xfe, 0x00]).unwrap_err();
    assert!(matches!(e, DecodeError::Malformed { .. }));
}

#[test]
fn encode_into_reuses_the_buffer() {
    let t = Torque {
        version: PROTOCOL_VERSION,
        seq: 1,
        t: 0.001,
        tau: vec![1.0; 23],
        status: TorqueStatus::Ok,
        reason: None,
        clipped: 0,
        received_us: None,
        stamp_us: None,
        certificate: None,
        token: None,
    };
    let mut buf = b"old content that is longer than nothing".to_vec();
    encode_into(&t, &mut buf);
    assert_eq!(buf, encode(&t));
}

/// Every f64 comes back bit for bit (serde_json's `float_roundtrip`), so a lock-step run over
/// Zenoh sees the same numbers as one in process.
#[test]
fn floats_round_trip_bit_for_bit() {
    let mut x = 0x1234_5678_9abc_def0_u64;
    let mut values = vec![
        0.013000000000000001,
        13.0 * 1e-3,
        0.1 + 0.2,
        f64::MIN_POSITIVE,
        f64::MAX,
        -0.0,
        5e-324,
    ];
    for _ in 0..10_000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let v = f64::from_bits(x);
        if v.is_finite() {
            values.push(v);
        }
    }
    let s = State {
        version: PROTOCOL_VERSION,
        seq: 1,
        t: 0.0,
        q: values.clone(),
        v: vec![],
        wrenches: vec![],
        stamp_us: None,
        token: None,
    };
    let back: State = decode(&encode(&s)).unwrap();
    for (a, b) in values.iter().zip(&back.q) {
        assert_eq!(a.to_bits(), b.to_bits(), "{a:e} came back as {b:e}");
    }
}
