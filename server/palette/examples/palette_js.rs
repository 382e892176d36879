//! Prints web/palette.js: `cargo run -p shellfrag-palette --example palette_js > web/palette.js`.

fn main() {
    print!("{}", shellfrag_palette::web::palette_js());
}
