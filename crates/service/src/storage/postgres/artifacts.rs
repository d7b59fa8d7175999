//! Run artifacts (PostgreSQL, as the SQLite backend): stored with the result the lease computed, read by result id.

use sqlx::Row;

use super::PgStore;
use crate::storage::*;

const INFO_COLUMNS: &str = "name, content_type, content_encoding, size, created_at, path";

fn info(row: &sqlx::postgres::PgRow) -> StoreResult<ArtifactInfo> {
    Ok(ArtifactInfo {
        name: row.try_get("name")?,
        content_type: row.try_get("content_type")?,
        content_encoding: row.try_get("content_encoding")?,
        size: row.try_get::<i64, _>("size")?.max(0) as u64,
        created_at: row.try_get("created_at")?,
        path: row.try_get("path")?,
    })
}

impl PgStore {
    pub(super) async fn put_artifacts_impl(
        &self,
        lease: Lease,
        artifacts: &[NewArtifact],
        now: Millis,
    ) -> StoreResult<u64> {
        let mut tx = self.pool.begin().await?;
        // Only the attempt that wrote the result attaches files to it.
        let result_id: Option<i64> = sqlx::query_scalar("SELECT id FROM results WHERE run_id = $1 AND attempt = $2")
            .bind(lease.run_id)
            .bind(lease.attempt)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(result_id) = result_id else { return Ok(0) };
        let mut stored = 0;
        for a in artifacts {
            let (data, path) = match &a.body {
                ArtifactBody::Bytes(b) => (Some(b.as_slice()), None),
                ArtifactBody::File { path, .. } => (None, Some(path.as_str())),
            };
            stored += sqlx::query(
                "INSERT INTO artifacts (result_id, name, content_type, content_encoding, size, data, path, created_at) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8) ON CONFLICT (result_id, name) DO NOTHING",
            )
            .bind(result_id)
            .bind(&a.name)
            .bind(&a.content_type)
            .bind(&a.content_encoding)
            .bind(a.size() as i64)
            .bind(data)
            .bind(path)
            .bind(now)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        }
        tx.commit().await?;
        Ok(stored)
    }

    pub(super) async fn list_artifacts_impl(&self, result_id: i64) -> StoreResult<Vec<ArtifactInfo>> {
        let sql = format!("SELECT {INFO_COLUMNS} FROM artifacts WHERE result_id = $1 ORDER BY id");
        let found = sqlx::query(&sql).bind(result_id).fetch_all(&self.pool).await?;
        found.iter().map(info).collect()
    }

    pub(super) async fn get_artifact_impl(&self, result_id: i64, name: &str) -> StoreResult<Option<Artifact>> {
        let sql = format!("SELECT {INFO_COLUMNS}, data FROM artifacts WHERE result_id = $1 AND name = $2");
        let found = sqlx::query(&sql).bind(result_id).bind(name).fetch_optional(&self.pool).await?;
        found.map(|row| Ok(Artifact { info: info(&row)?, data: row.try_get("data")? })).transpose()
    }
}
