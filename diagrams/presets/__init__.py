"""Shipped YAML configs of registered scenarios and studies (``basesense run NAME --config PRESET``)."""
