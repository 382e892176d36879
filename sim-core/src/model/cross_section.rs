//! Bond widths w from the tessellation; the cross-section is h w and the axial stiffness
//! E h w / l. The dual Voronoi edge is the rule consistent with the Voronoi masses (a radial
//! load then strains every bond alike); the others are not, which gives a static strain field
//! with a spread (docs/model-variants.md reports it).

use crate::config::CrossSection;
use crate::geometry::Mesh;

/// The width of every bond of `mesh` under `rule`; `rest_length` per bond.
pub fn widths(mesh: &Mesh, rest_length: &[f64], rule: CrossSection) -> Vec<f64> {
    match rule {
        CrossSection::DualEdge => mesh.dual_lengths.clone(),
        CrossSection::Equal => {
            let mean = mesh.dual_lengths.iter().sum::<f64>() / mesh.dual_lengths.len() as f64;
            vec![mean; mesh.dual_lengths.len()]
        }
        CrossSection::Triangles => {
            let area = mesh.triangle_areas();
            mesh.bond_triangles
                .iter()
                .zip(rest_length)
                .map(|(&[t1, t2], &l)| 2.0 * (area[t1 as usize] + area[t2 as usize]) / (3.0 * l))
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Placement;

    /// Both tessellation rules hand out the same area (sum of w l / 2 = the surface: the kites
    /// of the dual edges, and a third of each triangle per edge), but the triangle rule
    /// differs from the dual edge bond by bond; the equal rule has the dual edges' mean.
    #[test]
    fn rules_agree_on_average_and_differ_bond_by_bond() {
        let mesh = Mesh::generate(3000, 1.0, Placement::PoissonDisk, 0.5, 7).unwrap();
        let l = mesh.rest_lengths();
        let dual = widths(&mesh, &l, CrossSection::DualEdge);
        let tri = widths(&mesh, &l, CrossSection::Triangles);
        let eq = widths(&mesh, &l, CrossSection::Equal);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let area = |w: &[f64]| w.iter().zip(&l).map(|(w, l)| 0.5 * w * l).sum::<f64>();
        let sphere = 4.0 * std::f64::consts::PI;
        assert!((area(&dual) / sphere - 1.0).abs() < 0.01, "{}", area(&dual));
        assert!((area(&tri) / sphere - 1.0).abs() < 0.01, "{}", area(&tri));
        assert!((mean(&eq) - mean(&dual)).abs() < 1e-12 * mean(&dual));
        let rel: Vec<f64> = tri.iter().zip(&dual).map(|(t, d)| t / d - 1.0).collect();
        let spread = (rel.iter().map(|r| r * r).sum::<f64>() / rel.len() as f64).sqrt();
        assert!(
            spread > 0.05,
            "triangle widths differ from the dual edges by {spread}"
        );
    }
}
