//! Fragment class ids. Class ids are u16 in Rerun while fragment ids (the smallest node index of
//! the fragment) go up to N - 1, so a node's class id is its fragment's colour: 0 for the
//! largest fragment (by mass, neutral grey), otherwise `1 +` its index into the shared
//! fragment palette (shellfrag_palette, the colours of the page's 3D view and of Figure 3).

use shellfrag_palette::{colour_index, FRAGMENT_COLOURS, LARGEST_COLOUR};

/// Number of classes of the fragments that are not the largest one.
pub const PALETTE: u16 = FRAGMENT_COLOURS.len() as u16;

/// Class id of a node in fragment `fragment`, given the id of the largest fragment.
pub fn class_of(fragment: u32, largest: u32) -> u16 {
    if fragment == largest {
        0
    } else {
        1 + colour_index(fragment) as u16
    }
}

/// The colour of class id `k` (0 = the largest fragment) as RGB.
pub fn class_colour(k: u16) -> [u8; 3] {
    match k {
        0 => LARGEST_COLOUR,
        k => FRAGMENT_COLOURS[usize::from(k - 1)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shellfrag_palette::fragment_colour;

    #[test]
    fn a_class_has_its_fragments_colour_and_the_largest_is_zero() {
        assert_eq!(class_of(7, 7), 0);
        for f in 0..10_000u32 {
            let c = class_of(f, u32::MAX);
            assert!((1..=PALETTE).contains(&c));
            assert_eq!(class_colour(c), fragment_colour(f, u32::MAX));
        }
        assert_eq!(class_colour(0), LARGEST_COLOUR);
        assert_ne!(class_colour(1), class_colour(2));
    }
}
