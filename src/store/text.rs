//! Enumerations kept as TEXT columns: one spelling per value, the same in SQL, JSON and
//! requests, so that no migration is needed and no value is spelled twice.
//!
//! A stored spelling that names no value is an error, [`StoreError::Corrupt`] naming the table
//! and column, never a silent default.

use std::borrow::Cow;

use sqlx::postgres::{PgArgumentBuffer, PgTypeInfo};
use sqlx::sqlite::{SqliteArgumentValue, SqliteTypeInfo};
use sqlx::{Postgres, Sqlite};

use super::{StoreError, StoreResult};
use crate::fusion::FixSource;
use crate::fusion::pipeline::Mode;
use crate::fusion::tracker::MotionState;
use crate::rfid::{LocateMethod, Weighting};

/// An enumeration with one text spelling per value.
pub trait TextEnum: Copy + 'static {
    /// Every value, in the order messages list them.
    const ALL: &'static [Self];

    fn as_text(self) -> &'static str;

    fn from_text(text: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|v| v.as_text() == text)
    }

    /// Parses a request's `field`, or says which values it may take.
    fn parse_field(field: &str, text: &str) -> Result<Self, UnknownText> {
        Self::from_text(text).ok_or_else(|| UnknownText {
            field: field.to_owned(),
            value: text.to_owned(),
            allowed: Self::ALL
                .iter()
                .map(|v| v.as_text())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

/// A request named a value that the field does not take.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field} must be one of {allowed}, got {value:?}")]
pub struct UnknownText {
    pub field: String,
    pub value: String,
    pub allowed: String,
}

/// Reads `value` of `table.column` as a `T`, or reports the stored data corrupt.
pub(super) fn decode_text<T: TextEnum>(
    table: &'static str,
    column: &'static str,
    value: String,
) -> StoreResult<T> {
    T::from_text(&value).ok_or(StoreError::Corrupt {
        table,
        column,
        value,
    })
}

/// Implements [`TextEnum`] over the type's own `as_str`, binding as TEXT in SQLite and in
/// PostgreSQL (`sqlx::Type` and `sqlx::Encode`) and an OpenAPI string schema listing every value.
/// Reading goes through [`decode_text`], so that a bad value names where it was found.
macro_rules! text_enum {
    ($ty:ty, $schema:literal, [$($value:expr),+ $(,)?]) => {
        impl TextEnum for $ty {
            const ALL: &'static [Self] = &[$($value),+];

            fn as_text(self) -> &'static str {
                <$ty>::as_str(self)
            }
        }

        impl sqlx::Type<Sqlite> for $ty {
            fn type_info() -> SqliteTypeInfo {
                <str as sqlx::Type<Sqlite>>::type_info()
            }
        }

        impl<'q> sqlx::Encode<'q, Sqlite> for $ty {
            fn encode_by_ref(
                &self,
                args: &mut Vec<SqliteArgumentValue<'q>>,
            ) -> Result<sqlx::encode::IsNull, sqlx::error::BoxDynError> {
                args.push(SqliteArgumentValue::Text(Cow::Borrowed(self.as_text())));
                Ok(sqlx::encode::IsNull::No)
            }
        }

        impl sqlx::Type<Postgres> for $ty {
            fn type_info() -> PgTypeInfo {
                <str as sqlx::Type<Postgres>>::type_info()
            }
        }

        impl sqlx::Encode<'_, Postgres> for $ty {
            fn encode_by_ref(
                &self,
                buf: &mut PgArgumentBuffer,
            ) -> Result<sqlx::encode::IsNull, sqlx::error::BoxDynError> {
                <&str as sqlx::Encode<Postgres>>::encode(self.as_text(), buf)
            }
        }

        impl utoipa::PartialSchema for $ty {
            fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
                utoipa::openapi::schema::ObjectBuilder::new()
                    .schema_type(utoipa::openapi::schema::Type::String)
                    .enum_values(Some(Self::ALL.iter().map(|v| v.as_text())))
                    .into()
            }
        }

        impl utoipa::ToSchema for $ty {
            fn name() -> Cow<'static, str> {
                Cow::Borrowed($schema)
            }
        }
    };
}

text_enum!(
    Weighting,
    "Weighting",
    [Weighting::Idw, Weighting::Uniform, Weighting::Paper]
);
text_enum!(Mode, "FrameMode", [Mode::Fused, Mode::Rgb, Mode::Rfid]);
text_enum!(
    FixSource,
    "FixSource",
    [FixSource::Rfid, FixSource::Depth, FixSource::Rgb]
);
text_enum!(
    LocateMethod,
    "LocateMethod",
    [LocateMethod::Wknn, LocateMethod::Field]
);
text_enum!(
    MotionState,
    "MotionState",
    [
        MotionState::Unknown,
        MotionState::Stationary,
        MotionState::Moving
    ]
);
text_enum!(
    super::MissingMode,
    "MissingMode",
    [super::MissingMode::Penalty, super::MissingMode::Fill]
);
text_enum!(
    super::FrameStatus,
    "FrameStatus",
    [
        super::FrameStatus::Queued,
        super::FrameStatus::Done,
        super::FrameStatus::Failed
    ]
);
text_enum!(
    super::CaptureStatus,
    "CaptureStatus",
    [
        super::CaptureStatus::Recording,
        super::CaptureStatus::Done,
        super::CaptureStatus::Failed
    ]
);
text_enum!(
    super::SampleLabel,
    "SampleLabel",
    [
        super::SampleLabel::Frontal,
        super::SampleLabel::Side,
        super::SampleLabel::Negative
    ]
);
text_enum!(
    super::SampleOrigin,
    "SampleOrigin",
    [
        super::SampleOrigin::Upload,
        super::SampleOrigin::Drawn,
        super::SampleOrigin::Proposal,
        super::SampleOrigin::HeardElsewhere
    ]
);
text_enum!(
    crate::fusion::teaching::ProposedView,
    "ProposedView",
    [
        crate::fusion::teaching::ProposedView::Frontal,
        crate::fusion::teaching::ProposedView::Side
    ]
);

text_enum!(
    crate::auth::Role,
    "Role",
    [
        crate::auth::Role::Admin,
        crate::auth::Role::Installer,
        crate::auth::Role::Device,
        crate::auth::Role::Viewer,
        crate::auth::Role::Metrics
    ]
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_reads_back_from_its_spelling() {
        for &w in Weighting::ALL {
            assert_eq!(Weighting::from_text(w.as_text()), Some(w));
            assert_eq!(w.as_text().parse::<Weighting>().ok(), Some(w));
        }
        for &m in Mode::ALL {
            assert_eq!(
                serde_json::to_value(m).unwrap(),
                serde_json::json!(m.as_text())
            );
        }
        for &s in FixSource::ALL {
            assert_eq!(FixSource::parse(s.as_text()), Some(s));
        }
    }

    #[test]
    fn an_unknown_value_names_the_field_and_the_choices() {
        let refused = Weighting::parse_field("weighting", "closest").unwrap_err();
        assert_eq!(
            refused.to_string(),
            "weighting must be one of idw, uniform, paper, got \"closest\""
        );
    }

    #[test]
    fn a_bad_stored_value_is_corrupt_data() {
        let error = decode_text::<Weighting>("sites", "weighting", "closest".into()).unwrap_err();
        assert!(
            matches!(error, StoreError::Corrupt { table: "sites", column: "weighting", ref value } if value == "closest"),
            "{error}"
        );
    }
}
