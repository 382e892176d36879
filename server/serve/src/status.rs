//! The persisted state of a run (its state.json), and the text message that ends its stream.

use serde::{Deserialize, Serialize};
use sim_core::StopReason;

/// The life cycle of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    Queued,
    Running,
    Completed,
    Failed,
    Cancelled,
}

impl RunState {
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            RunState::Completed | RunState::Failed | RunState::Cancelled
        )
    }
    pub fn as_str(self) -> &'static str {
        match self {
            RunState::Queued => "queued",
            RunState::Running => "running",
            RunState::Completed => "completed",
            RunState::Failed => "failed",
            RunState::Cancelled => "cancelled",
        }
    }
}

/// A few headline numbers of a finished run (kept in state.json, shown by `GET /api/runs`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Brief {
    pub stop_reason: StopReason,
    pub steps: u64,
    pub sim_time_natural: f64,
    pub wall_s: f64,
    pub broken_bonds: u64,
    pub n_fragments: usize,
    pub m_max_over_m_tot: f64,
}

impl Brief {
    pub fn of(summary: &sim_core::RunSummary) -> Brief {
        Brief {
            stop_reason: summary.stop_reason,
            steps: summary.steps,
            sim_time_natural: summary.sim_time_natural,
            wall_s: summary.wall_s,
            broken_bonds: summary.broken_bonds,
            n_fragments: summary.n_fragments,
            m_max_over_m_tot: summary.m_max_over_m_tot,
        }
    }
}

/// The content of state.json.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Status {
    pub id: String,
    pub state: RunState,
    pub progress: f64,
    /// Unix time (s).
    pub created_at: f64,
    pub started_at: Option<f64>,
    pub finished_at: Option<f64>,
    /// Why the run failed or was cancelled.
    pub error: Option<String>,
    pub nodes: usize,
    pub record: bool,
    pub result: Option<Brief>,
    #[serde(default)]
    pub has_recording: bool,
}

/// The stream's closing text message: the summary of a completed run, else the end state with
/// the error (and the summary if the simulation ran). `summary` is summary.json's text and
/// `events` events.json's, put in as they are (each is serialised once, when the run ends);
/// the events come only with a summary.
pub fn end_message(
    state: RunState,
    error: &str,
    summary: Option<&[u8]>,
    events: Option<&[u8]>,
) -> String {
    let head = match (state, summary) {
        (RunState::Completed, Some(_)) => serde_json::json!({"type": "summary"}),
        (st, _) => serde_json::json!({"type": "end", "state": st.as_str(), "error": error}),
    }
    .to_string();
    fn text(b: Option<&[u8]>) -> Option<&str> {
        b.and_then(|s| std::str::from_utf8(s).ok())
    }
    let Some(summary) = text(summary) else {
        return head;
    };
    // A JSON object's text ends with its closing brace: the files become its last members.
    let mut out = format!(
        "{},\"summary\":{summary}",
        head.strip_suffix('}').unwrap_or(&head)
    );
    if let Some(events) = text(events) {
        out.push_str(",\"events\":");
        out.push_str(events);
    }
    out.push('}');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::{json, Value};

    fn parsed(message: &str) -> Value {
        serde_json::from_str(message).expect("the end message is JSON")
    }

    #[test]
    fn the_end_message_carries_the_summary_text_as_json() {
        let summary = b"{\n  \"steps\": 12,\n  \"masses\": [1.5, 2]\n}";
        assert_eq!(
            parsed(&end_message(RunState::Completed, "", Some(summary), None)),
            json!({"type": "summary", "summary": {"steps": 12, "masses": [1.5, 2]}})
        );
        let events = br#"{"counts": {"nucleations": 1}, "events": [{"kind": "nucleation"}]}"#;
        assert_eq!(
            parsed(&end_message(
                RunState::Completed,
                "",
                Some(summary),
                Some(events)
            )),
            json!({"type": "summary", "summary": {"steps": 12, "masses": [1.5, 2]},
                   "events": {"counts": {"nucleations": 1}, "events": [{"kind": "nucleation"}]}})
        );
        assert_eq!(
            parsed(&end_message(
                RunState::Cancelled,
                "by \"you\"",
                Some(summary),
                None
            )),
            json!({"type": "end", "state": "cancelled", "error": "by \"you\"",
                   "summary": {"steps": 12, "masses": [1.5, 2]}})
        );
        assert_eq!(
            parsed(&end_message(RunState::Failed, "setup", None, Some(b"{}"))),
            json!({"type": "end", "state": "failed", "error": "setup"})
        );
    }
}
