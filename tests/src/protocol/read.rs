//! Little-endian readers of the messages' fields, and the protocol version this client decodes.

pub(super) fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}
pub(super) fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}
pub(super) fn u64_at(b: &[u8], o: usize) -> u64 {
    u64::from_le_bytes(b[o..o + 8].try_into().unwrap())
}
pub(super) fn f64_at(b: &[u8], o: usize) -> f64 {
    f64::from_le_bytes(b[o..o + 8].try_into().unwrap())
}
pub(super) fn f32s(b: &[u8], o: usize, n: usize) -> Vec<f32> {
    (0..n)
        .map(|k| f32::from_le_bytes(b[o + 4 * k..o + 4 * k + 4].try_into().unwrap()))
        .collect()
}
pub(super) fn u32s(b: &[u8], o: usize, n: usize) -> Vec<u32> {
    (0..n).map(|k| u32_at(b, o + 4 * k)).collect()
}
pub(super) fn f32_at(b: &[u8], o: usize) -> f32 {
    f32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}

/// The protocol version this client decodes.
pub const PROTOCOL_VERSION: u8 = 3;
