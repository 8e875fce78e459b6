# acquire/: device interfaces and backends (see docs/architecture.md). Filled by the acquisition work.
