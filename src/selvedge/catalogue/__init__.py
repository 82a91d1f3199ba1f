"""The catalogue: samples, their maps and metadata, search; storage in a database and a blob store."""
