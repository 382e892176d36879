//! The reference stream client: follows a run's stream to its end, checks the message order
//! and layout of docs/protocol.md, and reconstructs the broken bonds and fragment ids.

use crate::protocol::{
    decode_frame, decode_topology, FragmentIds, Frame, Q16Box, Q16State, Topology,
    FLAG_Q16_CHANGES, FLAG_Q16_RESIDUALS,
};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;
use tungstenite::{Message, WebSocket};

#[derive(Debug, Default)]
pub struct StreamLog {
    pub hello: Option<serde_json::Value>,
    pub topology: Option<Topology>,
    /// Bytes of the topology message.
    pub topology_bytes: usize,
    pub frames: usize,
    pub key_frames: usize,
    pub final_frame: Option<Frame>,
    /// Every broken bond received, in order (key frame lists, then deltas).
    pub broken: Vec<u32>,
    pub fragment_ids: Option<Vec<u32>>,
    /// Frames with ids as deltas, with q16 positions, and with those as changes or residuals.
    pub delta_frames: usize,
    pub q16_frames: usize,
    pub q16_change_frames: usize,
    pub q16_residual_frames: usize,
    /// (step, positions, q16 box) of every frame, if asked for ([`watch_query`]).
    pub positions: Vec<(u64, Vec<f64>, Option<Q16Box>)>,
    /// Every binary message as received, if positions are kept.
    pub messages: Vec<Vec<u8>>,
    /// The summary (or end) message.
    pub end: Option<serde_json::Value>,
    pub errors: Vec<serde_json::Value>,
    pub close_code: Option<u16>,
    /// Protocol violations seen.
    pub violations: Vec<String>,
    pub bytes: usize,
}

impl StreamLog {
    pub fn assert_clean(&self) {
        assert!(
            self.violations.is_empty(),
            "protocol violations: {:?}",
            self.violations
        );
    }
}

pub type Ws = WebSocket<TcpStream>;

/// Opens the stream of a run (`query` e.g. "fps=10").
pub fn connect(addr: SocketAddr, id: &str, query: &str) -> Result<Ws, String> {
    connect_with(addr, id, query, &[]).map_err(|e| e.to_string())
}

/// Opens the stream of a run with extra headers on the upgrade request (a token, a cookie);
/// the handshake's error as tungstenite gives it (a refusal holds its HTTP answer).
pub fn connect_with(
    addr: SocketAddr,
    id: &str,
    query: &str,
    headers: &[(&str, &str)],
) -> Result<Ws, tungstenite::Error> {
    use tungstenite::client::IntoClientRequest;
    let stream = TcpStream::connect(addr)?;
    stream.set_read_timeout(Some(Duration::from_secs(60)))?;
    let url = format!("ws://{addr}/api/runs/{id}/stream?{query}");
    let mut req = url.into_client_request()?;
    for (name, value) in headers {
        let name = tungstenite::http::HeaderName::from_bytes(name.as_bytes())
            .map_err(tungstenite::http::Error::from)?;
        let value = tungstenite::http::HeaderValue::from_str(value)
            .map_err(tungstenite::http::Error::from)?;
        req.headers_mut().insert(name, value);
    }
    let (ws, _) = tungstenite::client(req, stream).map_err(|e| match e {
        tungstenite::HandshakeError::Failure(e) => e,
        tungstenite::HandshakeError::Interrupted(_) => tungstenite::Error::ConnectionClosed,
    })?;
    Ok(ws)
}

/// Follows an open stream to its close.
pub fn follow(ws: Ws) -> StreamLog {
    follow_inner(ws, false)
}

fn follow_inner(mut ws: Ws, keep_positions: bool) -> StreamLog {
    let mut log = StreamLog::default();
    let mut seen = std::collections::HashSet::new();
    let mut q16_state = Q16State::default();
    loop {
        let msg = match ws.read() {
            Ok(m) => m,
            Err(tungstenite::Error::ConnectionClosed) => break,
            Err(e) => {
                if log.close_code.is_none() {
                    log.violations.push(format!("read error before close: {e}"));
                }
                break;
            }
        };
        match msg {
            Message::Text(t) => {
                let v: serde_json::Value = match serde_json::from_str(t.as_str()) {
                    Ok(v) => v,
                    Err(e) => {
                        log.violations.push(format!("text not JSON: {e}"));
                        continue;
                    }
                };
                match v["type"].as_str() {
                    Some("hello") => {
                        if log.hello.is_some() || log.topology.is_some() {
                            log.violations.push("hello not first".into());
                        }
                        if v["protocol"] != crate::protocol::PROTOCOL_VERSION {
                            log.violations
                                .push(format!("hello protocol {}", v["protocol"]));
                        }
                        log.hello = Some(v);
                    }
                    Some("summary") | Some("end") => {
                        if log.end.is_some() {
                            log.violations.push("two end messages".into());
                        }
                        if v["type"] == "summary" && log.final_frame.is_none() {
                            log.violations.push("summary before the final frame".into());
                        }
                        log.end = Some(v);
                    }
                    Some("error") => log.errors.push(v),
                    _ => log.violations.push(format!("unknown text message {v}")),
                }
            }
            Message::Binary(b) => {
                log.bytes += b.len();
                if keep_positions {
                    log.messages.push(b.to_vec());
                }
                if log.hello.is_none() {
                    log.violations.push("binary before hello".into());
                }
                match b.first() {
                    Some(1) => match decode_topology(&b) {
                        Ok(t) => {
                            if log.topology.is_some() {
                                log.violations.push("second topology".into());
                            }
                            log.topology = Some(t);
                            log.topology_bytes = b.len();
                        }
                        Err(e) => log.violations.push(e),
                    },
                    Some(2) => match decode_frame(&b, &mut q16_state) {
                        Ok(f) => {
                            if keep_positions {
                                if let Some(p) = &f.positions {
                                    log.positions.push((f.step, p.clone(), f.q16));
                                }
                            }
                            check_frame(&mut log, &mut seen, f)
                        }
                        Err(e) => log.violations.push(e),
                    },
                    _ => log
                        .violations
                        .push(format!("unknown binary type {:?}", b.first())),
                }
            }
            Message::Close(c) => {
                log.close_code = Some(c.map(|c| u16::from(c.code)).unwrap_or(1005));
            }
            _ => {}
        }
    }
    log
}

fn check_frame(log: &mut StreamLog, seen: &mut std::collections::HashSet<u32>, f: Frame) {
    let Some(topo) = &log.topology else {
        log.violations.push("frame before topology".into());
        return;
    };
    if log.final_frame.is_some() {
        log.violations.push("frame after the final frame".into());
    }
    if f.n != topo.n {
        log.violations
            .push(format!("frame N {} != topology N {}", f.n, topo.n));
    }
    let first = log.frames == 0;
    if first != f.is_key() {
        log.violations
            .push(format!("key flag {} on frame {}", f.is_key(), log.frames));
    }
    let full_ids = matches!(f.fragment_ids, Some(FragmentIds::Full(_)));
    if first && !full_ids {
        log.violations
            .push("key frame without all fragment ids".into());
    }
    if f.positions.is_none() {
        log.violations.push("frame without positions".into());
    }
    for &b in &f.bonds {
        if b as usize >= topo.bonds.len() {
            log.violations.push(format!("bond index {b} out of range"));
        } else if !seen.insert(b) {
            log.violations.push(format!("bond {b} received twice"));
        }
    }
    log.broken.extend_from_slice(&f.bonds);
    let said = f.scalar(topo, "broken_bonds");
    if said != Some(log.broken.len() as f64) {
        log.violations.push(format!(
            "reconstructed {} broken bonds but the frame says {said:?}",
            log.broken.len(),
        ));
    }
    if f.scalars.len() != topo.scalars.len() {
        log.violations.push(format!(
            "frame has {} scalars, the topology's table {}",
            f.scalars.len(),
            topo.scalars.len()
        ));
    }
    if let Some(ids) = &f.fragment_ids {
        if matches!(ids, FragmentIds::Delta(_)) {
            log.delta_frames += 1;
        }
        match ids.apply(log.fragment_ids.take()) {
            Ok(ids) => {
                if let Some((i, id)) = ids
                    .iter()
                    .enumerate()
                    .find(|&(i, &id)| id as usize > i || ids[id as usize] != id)
                {
                    log.violations
                        .push(format!("fragment id {id} of node {i} is not a root"));
                }
                log.fragment_ids = Some(ids);
            }
            Err(e) => log.violations.push(e),
        }
    }
    if f.q16.is_some() {
        log.q16_frames += 1;
    }
    if f.flags & FLAG_Q16_CHANGES != 0 {
        log.q16_change_frames += 1;
    }
    if f.flags & FLAG_Q16_RESIDUALS != 0 {
        log.q16_residual_frames += 1;
    }
    log.frames += 1;
    if f.is_key() {
        log.key_frames += 1;
    }
    if f.is_final() {
        if !full_ids {
            log.violations
                .push("final frame without all fragment ids".into());
        }
        log.final_frame = Some(f);
    }
}

/// Connects and follows a stream to its end.
pub fn watch(addr: SocketAddr, id: &str, fps: u32) -> StreamLog {
    watch_query(addr, id, &format!("fps={fps}"), false)
}

/// Connects with a query string (e.g. "positions=q16&ids=delta") and follows the stream,
/// optionally keeping every frame's positions and every binary message.
pub fn watch_query(addr: SocketAddr, id: &str, query: &str, keep_positions: bool) -> StreamLog {
    match connect(addr, id, query) {
        Ok(ws) => follow_inner(ws, keep_positions),
        Err(e) => StreamLog {
            violations: vec![format!("connect: {e}")],
            ..Default::default()
        },
    }
}

/// Checks a finished stream against `GET /api/runs/{id}/fragments`.
pub fn compare_with_fragments(
    log: &StreamLog,
    fragments: &serde_json::Value,
) -> Result<(), String> {
    let want_broken: Vec<u32> = fragments["broken_bonds"]
        .as_array()
        .ok_or("no broken_bonds")?
        .iter()
        .map(|v| v.as_u64().unwrap() as u32)
        .collect();
    let want_ids: Vec<u32> = fragments["fragment_ids"]
        .as_array()
        .ok_or("no fragment_ids")?
        .iter()
        .map(|v| v.as_u64().unwrap() as u32)
        .collect();
    if log.broken != want_broken {
        return Err(format!(
            "broken bonds differ: stream has {}, REST has {}",
            log.broken.len(),
            want_broken.len()
        ));
    }
    if log.fragment_ids.as_deref() != Some(&want_ids[..]) {
        return Err("fragment ids differ".into());
    }
    Ok(())
}
