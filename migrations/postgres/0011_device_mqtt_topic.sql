-- PostgreSQL twin of migrations/0011: the topic an Impinj IoT reader in MQTT mode publishes
-- its tag events to; no two devices share one.
ALTER TABLE devices ADD COLUMN mqtt_topic TEXT;
CREATE UNIQUE INDEX devices_by_mqtt_topic ON devices (mqtt_topic) WHERE mqtt_topic IS NOT NULL;
