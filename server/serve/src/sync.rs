//! Locks that survive a panic.

/// Locks a mutex, ignoring poisoning (a panicking simulation thread must not take the server
/// down with it; the data behind our locks stays consistent at every await/unlock point).
pub fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}
