//! The floating-point operations of one bond, counted exactly: the bond models' formulas are
//! written once over `Real`, so running them on a number type that counts every operation
//! gives the kernel's per-bond arithmetic (the formulas only; the accumulator adds and the
//! dashpots are counted by hand in docs/performance.md).
//! `cargo run --release -p sim-core --example flop_count`

use sim_core::bond::beam::formulas::{axial_energy2, geometry, loads, rule_parts, Params};
use sim_core::bond::simd::{Real, M, V};
use sim_core::bond::spring::formulas::{energy_share, scaled_stretch, spring_force};
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};

thread_local! {
    /// add/sub, mul, div, sqrt, max (compare-select), neg, fused multiply-add.
    static OPS: Cell<[u64; 7]> = const { Cell::new([0; 7]) };
}

fn count(k: usize) {
    OPS.with(|c| {
        let mut a = c.get();
        a[k] += 1;
        c.set(a);
    });
}

fn take() -> [u64; 7] {
    OPS.with(|c| c.replace([0; 7]))
}

/// A number that counts the operations done on it.
#[derive(Clone, Copy, Debug)]
struct Counted(f64);

macro_rules! counted {
    ($tr:ident, $f:ident, $op:tt, $k:expr) => {
        impl $tr for Counted {
            type Output = Counted;
            fn $f(self, o: Counted) -> Counted {
                count($k);
                Counted(self.0 $op o.0)
            }
        }
    };
}
counted!(Add, add, +, 0);
counted!(Sub, sub, -, 0);
counted!(Mul, mul, *, 1);
counted!(Div, div, /, 2);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        count(5);
        Counted(-self.0)
    }
}

impl Real for Counted {
    fn splat(v: f64) -> Counted {
        Counted(v)
    }
    fn sqrt(self) -> Counted {
        count(3);
        Counted(self.0.sqrt())
    }
    fn max0(self) -> Counted {
        self.max(Counted(0.0))
    }
    fn max(self, o: Counted) -> Counted {
        count(4);
        Counted(if self.0 > o.0 { self.0 } else { o.0 })
    }
    fn mul_add(self, a: Counted, b: Counted) -> Counted {
        count(6);
        Counted(self.0.mul_add(a.0, b.0))
    }
    // One instruction each on the four-lane path (vfmsub, vfnmadd).
    fn mul_sub(self, a: Counted, b: Counted) -> Counted {
        count(6);
        Counted(self.0.mul_add(a.0, -b.0))
    }
    fn neg_mul_add(self, a: Counted, b: Counted) -> Counted {
        count(6);
        Counted((-self.0).mul_add(a.0, b.0))
    }
}

fn v(x: f64, y: f64, z: f64) -> V<Counted> {
    V::new(Counted(x), Counted(y), Counted(z))
}

/// One table row; a fused multiply-add counts as two flops and one instruction.
fn row(name: &str, ops: [u64; 7]) {
    let flops = ops[0] + ops[1] + ops[2] + ops[3] + 2 * ops[6];
    let instructions: u64 = ops.iter().sum();
    println!(
        "| {name} | {} | {} | {} | {} | {} | {} | {} | {flops} | {instructions} |",
        ops[0], ops[1], ops[2], ops[3], ops[4], ops[5], ops[6]
    );
}

fn main() {
    let c = Counted;
    let identity = M {
        cols: [v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(0.0, 0.0, 1.0)],
    };
    let p = Params {
        axis: v(1.0, 0.0, 0.0),
        normal: v(0.0, 0.0, 1.0),
        cn1: c(4.0),
        cn2: c(2.0),
        ct1: c(4.0),
        ct2: c(2.0),
        torsion: c(1.0),
        k: c(1.0),
        k_l0: c(1.0),
        rest_length: c(1.0),
        inv_strain_threshold: c(50.0),
        inv_bending_threshold: c(25.0),
    };
    println!(
        "| part | add/sub | mul | div | sqrt | max | neg | fma | flops (add + mul + div + sqrt + 2 fma) | operations |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    take();
    let g = geometry(
        &p,
        v(0.0, 0.0, 0.0),
        v(1.01, 0.01, 0.0),
        &identity,
        &identity,
    );
    let geometry_ops = take();
    row("beam: geometry (chord, turned frames)", geometry_ops);
    let _ = rule_parts(&g, &p);
    let rule_ops = take();
    row("beam: breaking rule", rule_ops);
    let _ = loads(&g, &p);
    let loads_ops = take();
    row("beam: forces, torques, bending energy", loads_ops);
    let _ = axial_energy2(&g, &p);
    row("beam: axial energy (diagnostic steps)", take());
    let sum = |a: [u64; 7], b: [u64; 7], d: [u64; 7]| std::array::from_fn(|k| a[k] + b[k] + d[k]);
    row("beam: every step", sum(geometry_ops, rule_ops, loads_ops));
    let d = v(1.01, 0.01, 0.0);
    let r2 = d.length_squared();
    let (_, inv_r) = spring_force(c(1.0), c(1.0), d, r2);
    let force_ops = take();
    row(
        "spring: length, force (every step, with d = x_j - x_i: +3 sub)",
        force_ops,
    );
    let dl = scaled_stretch(c(1.0), c(1.0), r2, inv_r);
    let _ = energy_share(c(0.5), dl, c(1.0));
    row("spring: energy (diagnostic steps)", take());
}
