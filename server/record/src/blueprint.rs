//! The layout of a recording: where each scalar is logged, and the viewer's blueprint. Both
//! follow [`Scalars::FIELDS`], so a scalar added there is recorded and plotted without a change
//! here.

use crate::story::{COUNT_PATH, LENGTH_PATH};
use crate::viewer_layout::{mesh_from_points, Layout, TimePanel, View, ViewerBlueprint};
use sim_core::{ScalarField, ScalarGroup, Scalars};

/// The entity path of a scalar: `plots/{group}/{name}`, e.g. `plots/energy/kinetic`.
pub fn scalar_path(f: &ScalarField) -> String {
    format!("plots/{}/{}", group_name(f.group), f.name)
}

/// The group's name as in the JSON of [`ScalarGroup`] (`energy`, `fragments`, `shape`).
fn group_name(g: ScalarGroup) -> String {
    serde_json::to_value(g)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{g:?}").to_lowercase())
}

/// The time-series views: one per group, the counts of a group apart from its other values
/// (broken bonds and fragments on one axis, M_max / M_tot on another), in table order, with
/// energies in `energy_unit`; then the cracks' count and total length.
fn plot_views(energy_unit: &str) -> Vec<View> {
    let mut keys: Vec<(ScalarGroup, bool)> = Vec::new();
    for f in &Scalars::FIELDS {
        if !keys.contains(&(f.group, f.integer)) {
            keys.push((f.group, f.integer));
        }
    }
    keys.into_iter()
        .map(|(group, integer)| {
            let fields: Vec<&ScalarField> = Scalars::FIELDS
                .iter()
                .filter(|f| f.group == group && f.integer == integer)
                .collect();
            let title = match group {
                ScalarGroup::Energy => format!("Energy ({energy_unit})"),
                _ => capitalised(
                    &fields
                        .iter()
                        .map(|f| f.label)
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
            };
            let paths: Vec<String> = fields
                .iter()
                .map(|f| format!("/{}", scalar_path(f)))
                .collect();
            View::new("TimeSeries", title).with_contents(paths)
        })
        .chain([View::new("TimeSeries", "Cracks: count, total length (R)")
            .with_contents([format!("/{COUNT_PATH}"), format!("/{LENGTH_PATH}")])])
        .collect()
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|first| first.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// The viewer layout. The `shell` entity holds the nodes (`Points3D`) and the static
/// triangles (`Mesh3D:triangle_indices`); the mesh visualizer takes its vertex positions
/// and class ids from the points' components, so the positions are stored once. Only the
/// surface is drawn: the nodes' points over it would hide the fragments' colours (the viewer
/// can turn their visualizer on).
pub fn blueprint(playback_speed: f64, energy_unit: &str) -> ViewerBlueprint {
    let shell = View::new("3D", "Shell (coloured by fragment)")
        .with_origin("/shell")
        .with_override("/shell", mesh_from_points());
    let cracks = View::new("3D", "Cracks, nucleations and mergers (reference sphere)")
        .with_contents(["/cracks/**", "/events/nucleations/**", "/events/mergers/**"]);
    let log = View::new("TextLog", "Crack events").with_origin("/events/log");
    let plots = Layout::Vertical(
        plot_views(energy_unit)
            .into_iter()
            .map(Layout::from)
            .chain([log.into()])
            .collect(),
    );
    ViewerBlueprint {
        root: Layout::Horizontal(
            vec![shell.into(), cracks.into(), plots],
            vec![2.0, 2.0, 1.5],
        ),
        time_panel: TimePanel {
            timeline: "sim_time",
            playback_speed,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scalar_has_a_path_under_its_group() {
        let paths: Vec<String> = Scalars::FIELDS.iter().map(scalar_path).collect();
        for p in [
            "plots/energy/kinetic",
            "plots/energy/released",
            "plots/fragments/broken_bonds",
            "plots/fragments/m_max_over_m_tot",
            "plots/shape/mean_radius",
        ] {
            assert!(paths.iter().any(|q| q == p), "{p} not in {paths:?}");
        }
        let views = plot_views("E*");
        assert!(views.len() >= 4, "{} plot views", views.len());
        assert_eq!(
            capitalised("broken bonds, fragments"),
            "Broken bonds, fragments"
        );
    }
}
