//! Reports: the tables sandswim writes (summary rows of every run), written atomically; the
//! charts ([`charts`]) and the study's page ([`html_report`]).

pub mod charts;
pub mod error;
pub mod html_report;
pub mod parquet_table;
pub mod summary;

pub use error::ReportError;
pub use summary::{read_row_json, write_row_json, write_summary_csv, Kinematics, RunStatus, SideView, SummaryRow, Value};
