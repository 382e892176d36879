//! The count of open WebSocket sessions: at most `--max-clients` at once, and the server's
//! shutdown waits until the last one has sent its close frame.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use tokio::sync::Notify;

#[derive(Default)]
pub struct Sessions {
    open: AtomicUsize,
    all_ended: Notify,
}

/// One open session; dropping it ends the session.
pub struct Session(Arc<Sessions>);

impl Drop for Session {
    fn drop(&mut self) {
        if self.0.open.fetch_sub(1, Ordering::AcqRel) == 1 {
            self.0.all_ended.notify_waiters();
        }
    }
}

impl Sessions {
    /// Opens a session, or `None` when `max` are open already.
    pub fn enter(self: &Arc<Self>, max: usize) -> Option<Session> {
        self.open
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
                (n < max).then_some(n + 1)
            })
            .ok()
            .map(|_| Session(self.clone()))
    }

    /// How many sessions are open.
    pub fn count(&self) -> usize {
        self.open.load(Ordering::Acquire)
    }

    /// Resolves when no session is open.
    pub async fn all_ended(&self) {
        loop {
            let ended = self.all_ended.notified();
            if self.count() == 0 {
                return;
            }
            ended.await;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sessions_over_the_limit_are_refused_until_one_ends() {
        let sessions = Arc::new(Sessions::default());
        let a = sessions.enter(2).expect("the first");
        let b = sessions.enter(2).expect("the second");
        assert!(sessions.enter(2).is_none(), "a third over a limit of 2");
        assert_eq!(sessions.count(), 2);
        drop(a);
        let c = sessions.enter(2).expect("room again");
        drop((b, c));
        assert_eq!(sessions.count(), 0);
    }

    #[tokio::test]
    async fn all_ended_waits_for_the_last_session() {
        let sessions = Arc::new(Sessions::default());
        let open = sessions.enter(1).unwrap();
        let waiting = tokio::spawn({
            let sessions = sessions.clone();
            async move { sessions.all_ended().await }
        });
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        assert!(!waiting.is_finished(), "a session is still open");
        drop(open);
        tokio::time::timeout(std::time::Duration::from_secs(5), waiting)
            .await
            .expect("all_ended resolves once the last session ends")
            .unwrap();
    }
}
