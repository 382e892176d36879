//! web/palette.js, the page's copy of the palette, generated from this crate so that the page
//! needs no request before it draws: [`palette_js`] is its text, the test below fails when the
//! file in web/ is not that text, and `cargo run -p shellfrag-palette --example palette_js >
//! web/palette.js` rewrites it.

use crate::colours::{hex, FRAGMENT_COLOURS, LARGEST_COLOUR};
use std::fmt::Write;

/// Colours per line of the generated array.
const PER_LINE: usize = 8;

/// The text of web/palette.js.
pub fn palette_js() -> String {
    let mut s = String::from(
        "// Fragment colours of the 3D view: a fixed palette, the largest fragment in neutral grey.\n\
         // Generated from server/palette (the one definition, shared with the recording and\n\
         // Figure 3); do not edit: `cargo run -p shellfrag-palette --example palette_js > web/palette.js`.\n\n\
         // Distinct colours for fragments (the largest one is drawn in neutral grey).\n\
         export const PALETTE = [\n",
    );
    for line in FRAGMENT_COLOURS.chunks(PER_LINE) {
        let quoted: Vec<String> = line.iter().map(|&c| format!("'{}'", hex(c))).collect();
        let _ = writeln!(s, "  {},", quoted.join(", "));
    }
    let _ = write!(
        s,
        "];\nexport const GREY = '{}';\n\n\
         /** Palette index of a fragment id (a hash, so a fragment keeps its colour while its id lives). */\n\
         export function paletteIndex(id) {{\n  \
           let h = Math.imul(id >>> 0, 2654435761) >>> 0;\n  \
           h = (h ^ (h >>> 15)) >>> 0;\n  \
           h = Math.imul(h, 2246822519) >>> 0;\n  \
           h = (h ^ (h >>> 13)) >>> 0;\n  \
           return h % PALETTE.length;\n\
         }}\n",
        hex(LARGEST_COLOUR)
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour_index;
    use std::path::PathBuf;

    fn web_palette() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../web/palette.js")
    }

    #[test]
    fn web_palette_js_is_generated_from_here() {
        let on_disk = std::fs::read_to_string(web_palette()).unwrap();
        assert!(
            on_disk == palette_js(),
            "web/palette.js is stale: run `cargo run -p shellfrag-palette --example palette_js > web/palette.js`"
        );
    }

    /// The page's hash gives the Rust one's colour (run with node where it is installed, as
    /// wherever the browser suite runs).
    #[test]
    fn the_page_picks_the_same_colour_as_rust() {
        let ids: Vec<u32> = (0..3000u32)
            .chain([65_535, 1 << 31, u32::MAX - 1])
            .collect();
        let script = format!(
            "import {{ paletteIndex, PALETTE, GREY }} from '{}';\n\
             console.log(JSON.stringify({{ idx: {ids:?}.map(paletteIndex), palette: PALETTE, grey: GREY }}));",
            web_palette().canonicalize().unwrap().display()
        );
        let out = match std::process::Command::new("node")
            .args(["--input-type=module", "-e", &script])
            .output()
        {
            Ok(o) => o,
            Err(e) => {
                eprintln!("node is not installed ({e}): the page's hash is not checked");
                return;
            }
        };
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let want_idx: Vec<String> = ids.iter().map(|&i| colour_index(i).to_string()).collect();
        let want_palette: Vec<String> = FRAGMENT_COLOURS
            .iter()
            .map(|&c| format!("\"{}\"", hex(c)))
            .collect();
        let want = format!(
            "{{\"idx\":[{}],\"palette\":[{}],\"grey\":\"{}\"}}\n",
            want_idx.join(","),
            want_palette.join(","),
            hex(LARGEST_COLOUR)
        );
        assert_eq!(String::from_utf8_lossy(&out.stdout), want);
    }
}
