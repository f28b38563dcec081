//! Granular media of the thesis, from the simulation columns of its tables 1 (3 mm glass) and 4
//! (6 mm plastic): grain size and density, and the contact laws between grains and between a
//! grain and a body.

use super::contact::ContactLaw;

#[derive(Clone, Debug, PartialEq)]
pub struct Medium {
    pub name: &'static str,
    pub diameter_m: f64,
    pub density_kg_m3: f64,
    pub particle_particle: ContactLaw,
    pub particle_body: ContactLaw,
}

/// Friction regularisation speed for the presets (m/s).
const V_REG: f64 = 1e-4;

impl Medium {
    /// 3 mm glass beads (table 1): k = 2·10⁶, G_n = 15, μ_pp = 0.10, μ_pb = 0.27, 2.47 g/cm³.
    pub fn glass_3mm() -> Medium {
        Medium {
            name: "glass-3mm",
            diameter_m: 3e-3,
            density_kg_m3: 2470.0,
            particle_particle: ContactLaw { k: 2e6, g_n: 15.0, mu: 0.10, v_reg: V_REG },
            particle_body: ContactLaw { k: 2e6, g_n: 15.0, mu: 0.27, v_reg: V_REG },
        }
    }

    /// 6 mm plastic spheres (table 4): k = 2·10⁵, G_n = 5, μ_pp = 0.08, μ_pb = 0.27, 1.03 g/cm³.
    pub fn plastic_6mm() -> Medium {
        Medium {
            name: "plastic-6mm",
            diameter_m: 6e-3,
            density_kg_m3: 1030.0,
            particle_particle: ContactLaw { k: 2e5, g_n: 5.0, mu: 0.08, v_reg: V_REG },
            particle_body: ContactLaw { k: 2e5, g_n: 5.0, mu: 0.27, v_reg: V_REG },
        }
    }

    pub fn by_name(name: &str) -> Option<Medium> {
        match name {
            "glass-3mm" => Some(Medium::glass_3mm()),
            "plastic-6mm" => Some(Medium::plastic_6mm()),
            _ => None,
        }
    }

    pub fn particle_mass(&self) -> f64 {
        self.density_kg_m3 * std::f64::consts::PI / 6.0 * self.diameter_m.powi(3)
    }
}
