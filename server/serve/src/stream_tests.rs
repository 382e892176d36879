//! Tests of the stream handler's query and client-message parsing (stream.rs).

use super::*;

#[test]
fn stream_options_parse_and_bad_values_name_the_field_and_the_choices() {
    let q = "fps=12&positions=q16changes&ids=delta&topology=compact&x=1";
    let Ok(o) = parse_query(Some(q)) else {
        panic!("{q} is valid")
    };
    assert_eq!(
        (o.fps, o.layout, o.ids_delta, o.compact_topology),
        (12, PositionLayout::Q16Changes, true, true)
    );
    for (q, field, error) in [
        (
            "positions=f16",
            "positions",
            "positions must be `f32`, `q16` or `q16changes`, got `f16`",
        ),
        ("ids=", "ids", "ids must be `full` or `delta`, got ``"),
        (
            "topology=small",
            "topology",
            "topology must be `full` or `compact`, got `small`",
        ),
    ] {
        let Err(e) = parse_query(Some(q)) else {
            panic!("{q} is not valid")
        };
        assert_eq!(
            (e.status, e.field.as_deref(), e.error.as_str()),
            (StatusCode::BAD_REQUEST, Some(field), error)
        );
    }
}
