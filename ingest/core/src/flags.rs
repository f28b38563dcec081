//! Per-frame quality flags. A frame stays in `midlines.csv` with its flags; one with a
//! disqualifying flag is left out of fits, while the informational ones (`rejoined`, `at-edge`,
//! `cut`, `low-contrast`) only say what the frame holds. Nothing is interpolated.

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Flags(pub u16);

impl Flags {
    pub const NO_BODY: Flags = Flags(1);
    pub const SEVERAL_BODIES: Flags = Flags(2);
    /// The body touches the frame's border or the field of view's edge (informational: a body
    /// that fills a flow tank's frame is normal; one cut short there is flagged `length-jump`).
    pub const AT_EDGE: Flags = Flags(4);
    pub const LENGTH_JUMP: Flags = Flags(8);
    /// The body's contrast is under 6 noise σ (informational: a coherent silhouette is tracked;
    /// one that is not shows as `length-jump` or `no-body`).
    pub const LOW_CONTRAST: Flags = Flags(16);
    /// The mask was broken and its pieces rejoined along the body (informational).
    pub const REJOINED: Flags = Flags(32);
    /// Head and tail could not be told apart with confidence.
    pub const HEAD_UNCERTAIN: Flags = Flags(64);
    pub const MIDLINE_FAILED: Flags = Flags(128);
    /// At the edge and cut there: the body runs on out of view across over half its width
    /// (informational: the fit leaves out lines short of the run's usual length).
    pub const CUT: Flags = Flags(256);
    /// The frame's pixels are the same as the frame before's: a camera or encoder that repeated
    /// a frame. It holds no new capture (its time is not the body's), so it is left out.
    pub const DUPLICATE: Flags = Flags(512);

    const NAMES: [(Flags, &'static str); 10] = [
        (Flags::NO_BODY, "no-body"),
        (Flags::SEVERAL_BODIES, "several-bodies"),
        (Flags::AT_EDGE, "at-edge"),
        (Flags::LENGTH_JUMP, "length-jump"),
        (Flags::LOW_CONTRAST, "low-contrast"),
        (Flags::REJOINED, "rejoined"),
        (Flags::HEAD_UNCERTAIN, "head-uncertain"),
        (Flags::MIDLINE_FAILED, "midline-failed"),
        (Flags::CUT, "cut"),
        (Flags::DUPLICATE, "duplicate"),
    ];

    pub fn contains(self, other: Flags) -> bool {
        self.0 & other.0 == other.0
    }
    pub fn insert(&mut self, other: Flags) {
        self.0 |= other.0;
    }
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The flags that say what a frame holds without disqualifying it.
    pub const INFORMATIONAL: Flags = Flags(Flags::REJOINED.0 | Flags::AT_EDGE.0 | Flags::LOW_CONTRAST.0 | Flags::CUT.0);

    /// Whether the frame's mid-line may enter fits: no flag but the informational ones.
    pub fn usable(self) -> bool {
        self.0 & !Flags::INFORMATIONAL.0 == 0
    }

    /// Parses `a|b` names (unknown names are ignored).
    pub fn parse(s: &str) -> Flags {
        let mut f = Flags::default();
        for name in s.split('|').filter(|n| !n.is_empty()) {
            if let Some((flag, _)) = Flags::NAMES.iter().find(|(_, n)| *n == name) {
                f.insert(*flag);
            }
        }
        f
    }

    /// `a|b` names, empty when clear.
    pub fn names(self) -> String {
        Flags::NAMES.iter().filter(|(f, _)| self.contains(*f)).map(|(_, n)| *n).collect::<Vec<_>>().join("|")
    }
}

impl std::ops::BitOr for Flags {
    type Output = Flags;
    fn bitor(self, o: Flags) -> Flags {
        Flags(self.0 | o.0)
    }
}
