"""The browser studio: a Viser page built from `web_panels/*.toml` around one `Session`."""
