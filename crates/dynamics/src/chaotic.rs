//! The five single 3-D chaotic benchmarks of METHOD.md §2.3.

use crate::{DynamicsError, Scalar, VectorField};

/// One of the benchmark systems with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChaoticSystem {
    /// ẋ = −y − z, ẏ = x + a y, ż = b + z(x − c).
    Rossler { a: f64, b: f64, c: f64 },
    /// ẋ = σ(y − x), ẏ = R x − y − x z, ż = x y − β z.
    Lorenz { sigma: f64, r: f64, beta: f64 },
    /// ẋ = −y² − z² − a x + a F, ẏ = x y − b x z − y + G, ż = b x y + x z − z.
    Lorenz84 { a: f64, b: f64, f: f64, g: f64 },
    /// ẋ = −y − z − a x + a F, ẏ = x y − b x z − y + G, ż = b x y + x z − z.
    Cord { a: f64, b: f64, f: f64, g: f64 },
    /// Double scroll: ẋ = α(y − x − g(x)), ẏ = x − y + z, ż = −β y,
    /// g(x) = m₁x + ½(m₀ − m₁)(|x + 1| − |x − 1|).
    Chua { alpha: f64, beta: f64, m0: f64, m1: f64 },
}

impl ChaoticSystem {
    /// Names accepted on the command line, in table order.
    pub const NAMES: [&'static str; 5] = ["rossler", "lorenz", "lorenz84", "cord", "chua"];

    /// The system with the study's parameters.
    pub fn by_name(name: &str) -> Result<Self, DynamicsError> {
        Ok(match name {
            "rossler" => ChaoticSystem::Rossler {
                a: 0.398,
                b: 2.0,
                c: 4.0,
            },
            "lorenz" => ChaoticSystem::Lorenz {
                sigma: 10.0,
                r: 28.0,
                beta: 8.0 / 3.0,
            },
            "lorenz84" => ChaoticSystem::Lorenz84 {
                a: 0.25,
                b: 4.0,
                f: 8.0,
                g: 1.0,
            },
            "cord" => ChaoticSystem::Cord {
                a: 0.258,
                b: 4.033,
                f: 8.0,
                g: 1.0,
            },
            "chua" | "double-scroll" => ChaoticSystem::Chua {
                alpha: 9.0,
                beta: 100.0 / 7.0,
                m0: -1.0 / 7.0,
                m1: 2.0 / 7.0,
            },
            _ => {
                return Err(DynamicsError::parameter(
                    "system",
                    name,
                    format!("expected one of {}", Self::NAMES.join(", ")),
                ));
            }
        })
    }

    pub fn name(&self) -> &'static str {
        match self {
            ChaoticSystem::Rossler { .. } => "rossler",
            ChaoticSystem::Lorenz { .. } => "lorenz",
            ChaoticSystem::Lorenz84 { .. } => "lorenz84",
            ChaoticSystem::Cord { .. } => "cord",
            ChaoticSystem::Chua { .. } => "chua",
        }
    }

    /// The RK4 step the study integrates with (0.01, Cord 0.001).
    pub fn default_step(&self) -> f64 {
        match self {
            ChaoticSystem::Cord { .. } => 0.001,
            _ => 0.01,
        }
    }
}

impl VectorField for ChaoticSystem {
    fn dim(&self) -> usize {
        3
    }

    #[inline(always)]
    fn eval<S: Scalar>(&self, s: &[S], ds: &mut [S]) {
        let (x, y, z) = (s[0], s[1], s[2]);
        let k = S::constant;
        match *self {
            ChaoticSystem::Rossler { a, b, c } => {
                ds[0] = -y - z;
                ds[1] = x + y.scale(a);
                ds[2] = k(b) + z * (x - k(c));
            }
            ChaoticSystem::Lorenz { sigma, r, beta } => {
                ds[0] = (y - x).scale(sigma);
                ds[1] = x.scale(r) - y - x * z;
                ds[2] = x * y - z.scale(beta);
            }
            ChaoticSystem::Lorenz84 { a, b, f, g } => {
                ds[0] = -y.square() - z.square() - x.scale(a) + k(a * f);
                ds[1] = x * y - (x * z).scale(b) - y + k(g);
                ds[2] = (x * y).scale(b) + x * z - z;
            }
            ChaoticSystem::Cord { a, b, f, g } => {
                ds[0] = -y - z - x.scale(a) + k(a * f);
                ds[1] = x * y - (x * z).scale(b) - y + k(g);
                ds[2] = (x * y).scale(b) + x * z - z;
            }
            ChaoticSystem::Chua { alpha, beta, m0, m1 } => {
                let one = k(1.0);
                let g = x.scale(m1) + ((x + one).abs() - (x - one).abs()).scale(0.5 * (m0 - m1));
                ds[0] = (y - x - g).scale(alpha);
                ds[1] = x - y + z;
                ds[2] = y.scale(-beta);
            }
        }
    }
}
