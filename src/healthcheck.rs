//! `tagsight healthcheck`: for container and systemd health probes.

use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum HealthError {
    #[error("cannot reach {url}")]
    Unreachable { url: String, source: reqwest::Error },
    #[error("{url} answered {status}")]
    Unhealthy {
        url: String,
        status: reqwest::StatusCode,
    },
}

/// GETs `<base>/healthz`; ok only for a 200 with `{"status":"ok"}`.
pub async fn check(base: &str) -> Result<(), Box<dyn std::error::Error>> {
    let url = format!("{}/healthz", base.trim_end_matches('/'));
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(5))
        .build()?;
    let response = client
        .get(&url)
        .send()
        .await
        .map_err(|source| HealthError::Unreachable {
            url: url.clone(),
            source,
        })?;
    let status = response.status();
    let body: serde_json::Value = response.json().await.unwrap_or_default();
    if status.is_success() && body["status"] == "ok" {
        println!("ok");
        Ok(())
    } else {
        Err(HealthError::Unhealthy { url, status }.into())
    }
}
