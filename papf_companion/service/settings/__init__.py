"""The service config's sections, one module each; `service/config.py` puts them together."""
