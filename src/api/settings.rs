//! Localisation settings as requests give them: bounds shared by the site handlers and the
//! per-request overrides of locate and leave-one-out evaluation.

use super::problem::ApiResult;
use super::validate;
use crate::rfid::{LocateParams, Weighting};
use crate::store::TextEnum;
use crate::tracking::SiteRuntime;

/// Fewest neighbours WKNN may average: one is plain nearest-neighbour.
pub const MIN_K: i64 = 1;
/// Most neighbours: beyond this the "nearest" neighbours span the whole floor of any survey we
/// know of, and each query costs a sort of that many candidates.
pub const MAX_K: i64 = 100;

/// Parses an optional request field naming one of `T`'s values.
pub fn parse_choice<T: TextEnum>(field: &str, text: Option<&str>) -> ApiResult<Option<T>> {
    Ok(text.map(|t| T::parse_field(field, t)).transpose()?)
}

/// The site's parameters with the request's overrides, validated.
pub fn overridden_params(
    runtime: &SiteRuntime,
    k: Option<usize>,
    weighting: Option<&str>,
) -> ApiResult<LocateParams> {
    let mut params = runtime.params;
    if let Some(k) = k {
        validate::int_in_range("k", k as i64, MIN_K, MAX_K)?;
        params.k = k;
    }
    if let Some(weighting) = weighting {
        params.weighting = Weighting::parse_field("weighting", weighting)?;
    }
    Ok(params)
}
