"""Reading and writing: JSON records and parquet tables (``tables``)."""
