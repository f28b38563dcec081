//! Granular media of the thesis, from the simulation columns of its tables 1 (3 mm glass) and 4
//! (6 mm plastic): grain size and density, and the contact laws between grains and between a
//! grain and a body — and custom media from TOML, starting from a preset or from scratch:
//!
//! ```toml
//! name = "glass-3mm-rough"
//! base = "glass-3mm"        # optional: start from a preset, then override
//! diameter_mm = 3.0
//! density_g_cm3 = 2.47
//! k = 2e6                   # N/m^1.5 (eq. 2)
//! g_n = 15.0                # N·s/m^1.5
//! mu_pp = 0.10              # particle–particle friction
//! mu_pb = 0.40              # particle–body friction
//! friction = "spring"       # optional: "spring" (default) or "coulomb" (contact::Tangential)
//! ```

use super::contact::{ContactLaw, Tangential};

#[derive(Clone, Debug, PartialEq)]
pub struct Medium {
    pub name: String,
    pub diameter_m: f64,
    pub density_kg_m3: f64,
    pub particle_particle: ContactLaw,
    pub particle_body: ContactLaw,
}

impl Medium {
    /// 3 mm glass beads (table 1): k = 2·10⁶, G_n = 15, μ_pp = 0.10, μ_pb = 0.27, 2.47 g/cm³.
    pub fn glass_3mm() -> Medium {
        Medium {
            name: "glass-3mm".into(),
            diameter_m: 3e-3,
            density_kg_m3: 2470.0,
            particle_particle: ContactLaw::new(2e6, 15.0, 0.10),
            particle_body: ContactLaw::new(2e6, 15.0, 0.27),
        }
    }

    /// 6 mm plastic spheres (table 4): k = 2·10⁵, G_n = 5, μ_pp = 0.08, μ_pb = 0.27, 1.03 g/cm³.
    pub fn plastic_6mm() -> Medium {
        Medium {
            name: "plastic-6mm".into(),
            diameter_m: 6e-3,
            density_kg_m3: 1030.0,
            particle_particle: ContactLaw::new(2e5, 5.0, 0.08),
            particle_body: ContactLaw::new(2e5, 5.0, 0.27),
        }
    }

    pub fn by_name(name: &str) -> Option<Medium> {
        match name {
            "glass-3mm" => Some(Medium::glass_3mm()),
            "plastic-6mm" => Some(Medium::plastic_6mm()),
            _ => None,
        }
    }

    /// A medium from TOML text (keys as in the module's example; `source` names the file in
    /// errors). Without `base`, every key is required.
    pub fn from_toml(text: &str, source: &str) -> Result<Medium, crate::DemError> {
        let table: toml::Table = text.parse().map_err(|e| crate::DemError::medium(source, format!("not valid TOML: {e}")))?;
        const KEYS: [&str; 9] = ["name", "base", "diameter_mm", "density_g_cm3", "k", "g_n", "mu_pp", "mu_pb", "friction"];
        if let Some(k) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(crate::DemError::medium(source, format!("unknown key `{k}` (expected one of {})", KEYS.join(", "))));
        }
        let number = |key: &str| -> Result<Option<f64>, crate::DemError> {
            match table.get(key) {
                None => Ok(None),
                Some(v) => match v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) {
                    Some(x) if x.is_finite() && x > 0.0 => Ok(Some(x)),
                    _ => Err(crate::DemError::medium(source, format!("key `{key}`: expected a positive number, found `{v}`"))),
                },
            }
        };
        let name = match table.get("name") {
            Some(v) => v.as_str().ok_or_else(|| crate::DemError::medium(source, "key `name`: expected a string"))?.to_string(),
            None => return Err(crate::DemError::medium(source, "key `name`: missing")),
        };
        let base = match table.get("base") {
            None => None,
            Some(v) => {
                let b = v.as_str().ok_or_else(|| crate::DemError::medium(source, "key `base`: expected a string"))?;
                Some(Medium::by_name(b).ok_or_else(|| {
                    crate::DemError::medium(source, format!("key `base`: `{b}` is not a preset (glass-3mm, plastic-6mm)"))
                })?)
            }
        };
        let need = |key: &str, from_base: Option<f64>| -> Result<f64, crate::DemError> {
            number(key)?
                .or(from_base)
                .ok_or_else(|| crate::DemError::medium(source, format!("key `{key}`: missing (and no `base` to take it from)")))
        };
        let b = base.as_ref();
        // In the order of the module's example, so the first key missing is the one named.
        let diameter_m = need("diameter_mm", b.map(|m| m.diameter_m * 1e3))? * 1e-3;
        let density_kg_m3 = need("density_g_cm3", b.map(|m| m.density_kg_m3 / 1e3))? * 1e3;
        let (k, g_n) = (need("k", b.map(|m| m.particle_particle.k))?, need("g_n", b.map(|m| m.particle_particle.g_n))?);
        let (mu_pp, mu_pb) = (need("mu_pp", b.map(|m| m.particle_particle.mu))?, need("mu_pb", b.map(|m| m.particle_body.mu))?);
        let tangential = match table.get("friction") {
            None => b.map(|m| m.particle_particle.tangential).unwrap_or_default(),
            Some(v) => Tangential::parse(v.as_str().unwrap_or_default())
                .map_err(|e| crate::DemError::medium(source, format!("key `friction`: found `{v}`: {e}")))?,
        };
        Ok(Medium {
            name,
            diameter_m,
            density_kg_m3,
            particle_particle: ContactLaw { k, g_n, mu: mu_pp, tangential },
            particle_body: ContactLaw { k, g_n, mu: mu_pb, tangential },
        })
    }

    /// A medium from a TOML file (see [`Medium::from_toml`]).
    pub fn load(path: &std::path::Path) -> Result<Medium, crate::DemError> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::DemError::io(path, e))?;
        Medium::from_toml(&text, &path.display().to_string())
    }

    /// Both laws (grain–grain and grain–body) with the tangential law `t`.
    pub fn set_tangential(&mut self, t: Tangential) {
        self.particle_particle.tangential = t;
        self.particle_body.tangential = t;
    }

    /// Duration of a head-on grain–grain contact at impact speed `v` (m/s), undamped.
    pub fn contact_time(&self, v: f64) -> f64 {
        self.particle_particle.contact_time(self.particle_mass() / 2.0, v)
    }

    /// A warning when `dt` exceeds a tenth of the contact time at 1 m/s.
    pub fn dt_warning(&self, dt: f64) -> Option<String> {
        let t_c = self.contact_time(1.0);
        (dt > 0.1 * t_c)
            .then(|| format!("warning: dt = {dt:e} s is more than a tenth of {}'s contact time at 1 m/s ({t_c:.2e} s)", self.name))
    }

    /// The time step the engine uses by default: a tenth of the contact time at 1 m/s (faster
    /// than grains move in these tests), rounded down to one significant figure.
    pub fn default_dt(&self) -> f64 {
        let dt = self.contact_time(1.0) / 10.0;
        let p = 10f64.powf(dt.log10().floor());
        (dt / p).floor() * p
    }

    /// The time step of a run recorded every `interval` seconds: the longest that is at most a
    /// tenth of the contact time at 1 m/s and divides `interval` a whole number of times (the
    /// records fall on steps). Up to a fifth longer than [`Medium::default_dt`]'s round figure
    /// (12.0 µs against 10 µs for the 3 mm glass, 47.6 µs against 40 µs for the 6 mm plastic),
    /// so a swim takes that many fewer steps for the same bound on the contact's resolution.
    pub fn step_dividing(&self, interval: f64) -> f64 {
        let limit = self.contact_time(1.0) / 10.0;
        interval / (interval / limit).ceil()
    }

    pub fn particle_mass(&self) -> f64 {
        self.density_kg_m3 * std::f64::consts::PI / 6.0 * self.diameter_m.powi(3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_time_steps_are_a_tenth_of_the_contact_time_or_less() {
        for m in [Medium::glass_3mm(), Medium::plastic_6mm()] {
            let dt = m.default_dt();
            assert!(dt <= 0.1 * m.contact_time(1.0) && dt > 0.05 * m.contact_time(1.0), "{}: {dt}", m.name);
            assert!(m.dt_warning(dt).is_none() && m.dt_warning(3.0 * dt).is_some());
        }
        assert_eq!(Medium::glass_3mm().default_dt(), 1e-5);
    }

    #[test]
    fn a_swim_s_step_is_the_longest_within_the_bound_that_divides_its_records() {
        for m in [Medium::glass_3mm(), Medium::plastic_6mm()] {
            let (interval, limit) = (1e-3, 0.1 * m.contact_time(1.0));
            let dt = m.step_dividing(interval);
            let per_record = interval / dt;
            assert!((per_record - per_record.round()).abs() < 1e-9, "{}: {per_record} steps per record", m.name);
            assert!(dt <= limit && m.dt_warning(dt).is_none(), "{}: {dt} over {limit}", m.name);
            let longer = interval / (per_record.round() - 1.0);
            assert!(longer > limit, "{}: {longer} would do", m.name);
            assert!(dt >= m.default_dt(), "{}", m.name);
        }
    }

    #[test]
    fn custom_media_from_toml() {
        // A preset with one law changed.
        let rough = Medium::from_toml("name = \"glass-rough\"\nbase = \"glass-3mm\"\nmu_pb = 0.4\n", "rough.toml").unwrap();
        let glass = Medium::glass_3mm();
        assert_eq!(rough.particle_body.mu, 0.4);
        assert_eq!(
            (rough.diameter_m, rough.density_kg_m3, rough.particle_particle),
            (glass.diameter_m, glass.density_kg_m3, glass.particle_particle)
        );
        // From scratch, the table 4 values give the preset back.
        let text = "name = \"p\"\ndiameter_mm = 6\ndensity_g_cm3 = 1.03\nk = 2e5\ng_n = 5\nmu_pp = 0.08\nmu_pb = 0.27\n";
        let p = Medium::from_toml(text, "p.toml").unwrap();
        let plastic = Medium::plastic_6mm();
        assert!((p.diameter_m - plastic.diameter_m).abs() < 1e-15 && (p.density_kg_m3 - plastic.density_kg_m3).abs() < 1e-9);
        assert_eq!((p.particle_particle, p.particle_body), (plastic.particle_particle, plastic.particle_body));
        // Errors name the file and the key.
        let e = Medium::from_toml("name = \"x\"\ndiameter_mm = 3\n", "x.toml").unwrap_err().to_string();
        assert!(e.contains("x.toml") && e.contains("density_g_cm3") && e.contains("missing"), "{e}");
        let e = Medium::from_toml("name = \"x\"\nbase = \"glass-3mm\"\nmu_pp = -1\n", "x.toml").unwrap_err().to_string();
        assert!(e.contains("mu_pp") && e.contains("positive"), "{e}");
        let e = Medium::from_toml("name = \"x\"\nbase = \"sand\"\n", "x.toml").unwrap_err().to_string();
        assert!(e.contains("`sand` is not a preset"), "{e}");
        let e = Medium::from_toml("name = \"x\"\nbase = \"glass-3mm\"\nfrictions = 1\n", "x.toml").unwrap_err().to_string();
        assert!(e.contains("unknown key `frictions`"), "{e}");
        // The tangential law: springs by default, Coulomb's on both laws when asked, else refused.
        assert_eq!(rough.particle_particle.tangential, Tangential::Spring);
        let c = Medium::from_toml("name = \"c\"\nbase = \"glass-3mm\"\nfriction = \"coulomb\"\n", "c.toml").unwrap();
        assert_eq!((c.particle_particle.tangential, c.particle_body.tangential), (Tangential::Coulomb, Tangential::Coulomb));
        assert_eq!(ContactLaw { tangential: Tangential::Spring, ..c.particle_particle }, glass.particle_particle);
        let e = Medium::from_toml("name = \"x\"\nbase = \"glass-3mm\"\nfriction = \"sticky\"\n", "x.toml").unwrap_err().to_string();
        assert!(e.contains("x.toml") && e.contains("`friction`") && e.contains("coulomb"), "{e}");
    }
}
