-- Finger-Eye study server, schema version 1.
-- Every row carries the device it came from (device_uid, a random id each device's database
-- draws once) and its per-device sequence (seq: the row's id in the device's SQLite log), so
-- (device_uid, seq) is the primary key and a row sent twice is a no-op (ON CONFLICT DO NOTHING).
-- Applied by `fingereye study init` as the study's owner role; see docs/study.md.

CREATE TABLE study_info (
    id integer PRIMARY KEY CHECK (id = 1),
    study_uid text NOT NULL,
    created_at timestamptz NOT NULL DEFAULT now()
);
INSERT INTO study_info (id, study_uid) VALUES (1, md5(random()::text || clock_timestamp()::text));

CREATE TABLE sessions (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    user_name text NOT NULL,
    device_label text NOT NULL,
    mode text NOT NULL,
    profile_json text NOT NULL,
    started_unix_s double precision NOT NULL,
    last_seen_unix_s double precision NOT NULL,
    ended_unix_s double precision,
    end_reason text,
    PRIMARY KEY (device_uid, seq)
);

CREATE TABLE electrode_samples (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    session_seq bigint NOT NULL,
    t_unix_s double precision NOT NULL,
    electrode integer NOT NULL,
    mean_current_ma double precision NOT NULL,
    max_current_ma double precision NOT NULL,
    voltage_v double precision NOT NULL,
    impedance_kohm double precision NOT NULL,
    PRIMARY KEY (device_uid, seq)
);
CREATE INDEX electrode_samples_session ON electrode_samples (device_uid, session_seq);

CREATE TABLE words (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    session_seq bigint NOT NULL,
    t_unix_s double precision NOT NULL,
    word text NOT NULL,
    cells text NOT NULL,
    PRIMARY KEY (device_uid, seq)
);
CREATE INDEX words_session ON words (device_uid, session_seq);

CREATE TABLE session_events (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    session_seq bigint NOT NULL,
    t_unix_s double precision NOT NULL,
    kind text NOT NULL,
    code text NOT NULL,
    detail text NOT NULL,
    value double precision,
    electrode integer,
    PRIMARY KEY (device_uid, seq)
);
CREATE INDEX session_events_session ON session_events (device_uid, session_seq);

CREATE TABLE comfort_ratings (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    session_seq bigint NOT NULL,
    t_unix_s double precision NOT NULL,
    rating integer NOT NULL,
    via text NOT NULL,
    PRIMARY KEY (device_uid, seq)
);

CREATE TABLE adverse_events (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    session_seq bigint NOT NULL,
    t_unix_s double precision NOT NULL,
    kind text NOT NULL,
    note text NOT NULL,
    PRIMARY KEY (device_uid, seq)
);

CREATE TABLE calibrations (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    user_name text NOT NULL,
    electrode integer,
    method text NOT NULL,
    threshold_ma double precision NOT NULL,
    comfort_max_ma double precision NOT NULL,
    trials_json text NOT NULL,
    t_unix_s double precision NOT NULL,
    PRIMARY KEY (device_uid, seq)
);

CREATE TABLE recognition_tests (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    user_name text NOT NULL,
    session_seq bigint,
    kind text NOT NULL,
    started_unix_s double precision NOT NULL,
    accuracy double precision NOT NULL,
    mean_response_s double precision,
    confusion_json text NOT NULL,
    PRIMARY KEY (device_uid, seq)
);

CREATE TABLE recognition_trials (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    test_seq bigint NOT NULL,
    t_unix_s double precision NOT NULL,
    presented text NOT NULL,
    answered text NOT NULL,
    correct integer NOT NULL,
    response_s double precision,
    via text NOT NULL,
    PRIMARY KEY (device_uid, seq)
);

CREATE TABLE audit_log (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    t_unix_s double precision NOT NULL,
    actor text NOT NULL,
    action text NOT NULL,
    user_name text,
    detail_json text NOT NULL,
    PRIMARY KEY (device_uid, seq)
);

-- Which study participant a device's user is: appended by `fingereye study enrol` on the
-- device; the latest enrolment of a (device_uid, user_name) wins.
CREATE TABLE enrolments (
    device_uid text NOT NULL,
    seq bigint NOT NULL,
    user_name text NOT NULL,
    participant_code text NOT NULL,
    t_unix_s double precision NOT NULL,
    PRIMARY KEY (device_uid, seq)
);

-- Least privilege. Group roles (NOLOGIN); a login role per device or clinician is made a
-- member of one of them (docs/study.md). Devices only add rows; clinicians only read.
DO $$
BEGIN
    IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'fingereye_device') THEN
        CREATE ROLE fingereye_device NOLOGIN;
    END IF;
    IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'fingereye_clinician') THEN
        CREATE ROLE fingereye_clinician NOLOGIN;
    END IF;
END
$$;

REVOKE ALL ON ALL TABLES IN SCHEMA public FROM PUBLIC;
GRANT USAGE ON SCHEMA public TO fingereye_device, fingereye_clinician;
GRANT INSERT ON sessions, electrode_samples, words, session_events, comfort_ratings,
    adverse_events, calibrations, recognition_tests, recognition_trials, audit_log, enrolments
    TO fingereye_device;
-- A device reads only which study this is (its acknowledgements are kept per study) and the
-- schema version (it refuses to sync to a schema it does not know).
GRANT SELECT ON study_info, study_schema_migrations TO fingereye_device;
GRANT SELECT ON ALL TABLES IN SCHEMA public TO fingereye_clinician;
