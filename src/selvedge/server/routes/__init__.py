"""The API's routers: samples, files, meta (health, vocabulary)."""
