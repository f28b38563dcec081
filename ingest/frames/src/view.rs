//! How a run was filmed.

/// How the run was filmed; decides the contrast the tracker expects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum View {
    XrayDorsal,
    XraySagittal,
    Overhead,
    Visible,
}

impl View {
    pub const ALL: [View; 4] = [View::XrayDorsal, View::XraySagittal, View::Overhead, View::Visible];
    pub fn name(self) -> &'static str {
        match self {
            View::XrayDorsal => "xray-dorsal",
            View::XraySagittal => "xray-sagittal",
            View::Overhead => "overhead",
            View::Visible => "visible",
        }
    }
    pub fn parse(s: &str) -> Option<View> {
        View::ALL.into_iter().find(|v| v.name() == s)
    }
}
