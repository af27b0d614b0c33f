//! `stewart simulate --live`: a Foxglove WebSocket client (subprotocol
//! `foxglove.sdk.v1`, the one the SDK's server negotiates: it answers an
//! offer of only the older `foxglove.websocket.v1` with HTTP 400) receives the server's info and the run's
//! channels, subscribes to `/tf` and decodes its messages, which must be the
//! messages of the same run's MCAP file.
//!
//! Deterministic by design: the server binds a port of the system's choice
//! (`--port 0`, printed on stderr) and `--wait-for-client` holds the first
//! record until the client has subscribed, so no message is sent before.

use foxglove::Decode;
use foxglove::messages::FrameTransforms;
use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::Duration;
use tungstenite::Message;
use tungstenite::client::IntoClientRequest;

#[test]
fn a_client_receives_the_runs_transforms_as_in_the_file() {
    let dir = std::env::temp_dir().join(format!("stewart-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mcap = dir.join("run.mcap");
    let _ = std::fs::remove_file(&mcap);
    let mut child = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(["simulate", "--live", "--port", "0", "--speed", "0", "--wait-for-client", "--duration", "1"])
        .args(["--no-progress", "--out"])
        .arg(&mcap)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let address = loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "the server never said where it listens");
        if let Some(rest) = line.trim().strip_prefix("live view on ws://") {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
    let stream = TcpStream::connect(&address).unwrap();
    // a generous bound, so that a broken server fails the test instead of hanging it
    stream.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let mut request = format!("ws://{address}").into_client_request().unwrap();
    request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, response) = tungstenite::client(request, stream).expect("handshake");
    assert_eq!(response.headers()["Sec-WebSocket-Protocol"], "foxglove.sdk.v1");

    // serverInfo first, then the channels (in one or several advertise ops)
    let mut server_info = false;
    let mut channels: BTreeMap<String, u64> = BTreeMap::new();
    while !["/tf", "/scene", "/state"].iter().all(|t| channels.contains_key(*t)) {
        let Message::Text(text) = ws.read().expect("a text frame") else { continue };
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        match v["op"].as_str() {
            Some("serverInfo") => server_info = true,
            Some("advertise") => {
                for c in v["channels"].as_array().unwrap() {
                    assert_eq!(c["encoding"], "protobuf", "{c}");
                    channels.insert(c["topic"].as_str().unwrap().into(), c["id"].as_u64().unwrap());
                    if c["topic"] == "/tf" {
                        assert_eq!(c["schemaName"], "foxglove.FrameTransforms");
                    }
                }
            }
            _ => {}
        }
    }
    assert!(server_info, "no serverInfo before the channels");
    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channels["/tf"]}]});
    ws.send(Message::Text(subscribe.to_string().into())).unwrap();

    // binary frames until the server stops at the end of the run
    let mut received: Vec<(u64, Vec<u8>)> = Vec::new();
    loop {
        match ws.read() {
            Ok(Message::Binary(b)) => {
                assert_eq!(b[0], 0x01, "a message data frame");
                assert_eq!(u32::from_le_bytes(b[1..5].try_into().unwrap()), 7, "our subscription");
                received.push((u64::from_le_bytes(b[5..13].try_into().unwrap()), b[13..].to_vec()));
            }
            Ok(Message::Close(_)) | Err(tungstenite::Error::ConnectionClosed | tungstenite::Error::Protocol(_)) => {
                break;
            }
            Err(tungstenite::Error::Io(e)) if e.kind() != std::io::ErrorKind::WouldBlock => break,
            Ok(_) => {}
            Err(e) => panic!("{e}"),
        }
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");

    // the same run's file, /tf by log time
    let bytes = std::fs::read(&mcap).unwrap();
    let mut file_tf = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/tf" {
            file_tf.insert(m.log_time, m.data.into_owned());
        }
    }
    assert!(received.len() >= 50, "only {} /tf messages", received.len());
    let mut times = BTreeSet::new();
    for (ns, data) in &received {
        let tf = FrameTransforms::decode(&data[..]).expect("a FrameTransforms");
        let expected = FrameTransforms::decode(&file_tf[ns][..]).unwrap();
        assert_eq!(tf, expected, "at {ns} ns");
        let platform = &tf.transforms[0];
        assert_eq!(platform.child_frame_id, "platform");
        let stamp = platform.timestamp.unwrap();
        assert_eq!(stamp.sec() as u64 * 1_000_000_000 + stamp.nsec() as u64, *ns, "log time = simulated time");
        times.insert(*ns);
    }
    assert_eq!(times.len(), received.len(), "each record once");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_port_in_use_or_a_bad_speed_is_one_line_not_a_panic() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let out = Command::new(env!("CARGO_BIN_EXE_stewart"))
        .args(["simulate", "--live", "--port", &port, "--no-mcap", "--duration", "0.01", "--no-progress"])
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains(&format!("cannot serve the live view on 127.0.0.1:{port}")), "{stderr}");
    assert!(stderr.contains("in use"), "{stderr}");
    // a negative speed, and one so slow that its waits overflow the clock
    for speed in ["-1", "1e-308"] {
        let out = Command::new(env!("CARGO_BIN_EXE_stewart"))
            .args(["simulate", "--live", "--port", "0", &format!("--speed={speed}"), "--no-mcap", "--duration", "0.01"])
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(2));
        let rule = format!("--speed: must be 0 (as fast as possible) or a finite number >= 1e-6, not {speed}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(&rule), "{}", String::from_utf8_lossy(&out.stderr));
    }
    for (args, message) in [
        (&["--live", "--port", "70000"][..], "--port: must be a TCP port, 0 to 65535, not 70000"),
        (&["--port", "9000"][..], "--port needs --live"),
        (&["--wait-for-client"][..], "--wait-for-client needs --live"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_stewart"))
            .args(["simulate", "--no-mcap", "--duration", "0.01"])
            .args(args)
            .output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
}
