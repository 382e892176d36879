//! The palette itself: the colours, the hash that picks one for a fragment id, and the hex
//! form pictures write.

/// The colours of the fragments other than the largest one.
pub const FRAGMENT_COLOURS: [[u8; 3]; 24] = [
    [0xe6, 0x19, 0x4b],
    [0x3c, 0xb4, 0x4b],
    [0x43, 0x63, 0xd8],
    [0xf5, 0x82, 0x31],
    [0x91, 0x1e, 0xb4],
    [0x42, 0xd4, 0xf4],
    [0xf0, 0x32, 0xe6],
    [0xbf, 0xef, 0x45],
    [0x46, 0x99, 0x90],
    [0xc4, 0x7f, 0x2c],
    [0xd3, 0x5f, 0x5f],
    [0xa3, 0xa3, 0x2b],
    [0x5b, 0x6e, 0xe1],
    [0xff, 0xe1, 0x19],
    [0xb3, 0x9d, 0xdb],
    [0x66, 0xd1, 0x9e],
    [0xf7, 0xa1, 0xc4],
    [0xff, 0xb8, 0x70],
    [0x8e, 0x5b, 0xd0],
    [0x1f, 0x77, 0xb4],
    [0x2c, 0xa0, 0x2c],
    [0xd6, 0x27, 0x28],
    [0x94, 0x67, 0xbd],
    [0x17, 0xbe, 0xcf],
];

/// The colour of the largest fragment: neutral grey.
pub const LARGEST_COLOUR: [u8; 3] = [0xb9, 0xbe, 0xc7];

/// The index into [`FRAGMENT_COLOURS`] of fragment `id`: the multiply-xorshift steps of a
/// 32-bit integer hash (web/palette.js spells the same steps with `Math.imul`).
pub fn colour_index(id: u32) -> usize {
    let mut h = id.wrapping_mul(2_654_435_761);
    h ^= h >> 15;
    h = h.wrapping_mul(2_246_822_519);
    h ^= h >> 13;
    (h % FRAGMENT_COLOURS.len() as u32) as usize
}

/// The colour of fragment `id` when `largest` is the id of the largest fragment.
pub fn fragment_colour(id: u32, largest: u32) -> [u8; 3] {
    if id == largest {
        LARGEST_COLOUR
    } else {
        FRAGMENT_COLOURS[colour_index(id)]
    }
}

/// `#rrggbb`, as SVG and CSS write a colour.
pub fn hex([r, g, b]: [u8; 3]) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_is_grey_and_the_others_spread_over_the_palette() {
        assert_eq!(fragment_colour(7, 7), LARGEST_COLOUR);
        assert_eq!(hex(LARGEST_COLOUR), "#b9bec7");
        assert_eq!(hex(FRAGMENT_COLOURS[0]), "#e6194b");
        let mut used = [0u32; FRAGMENT_COLOURS.len()];
        for id in 0..24_000u32 {
            used[colour_index(id)] += 1;
        }
        // Every colour is used, none more than twice as often as the mean of 1000.
        assert!(used.iter().all(|&n| n > 500 && n < 2000), "{used:?}");
        // Neighbouring ids rarely share a colour (1/24 by chance).
        let same = (0..24_000u32)
            .filter(|&id| colour_index(id) == colour_index(id + 1))
            .count();
        assert!(same < 2000, "{same} neighbours share a colour");
    }
}
