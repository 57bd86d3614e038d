-- The activity log, append-only: rows are added, and removed only by the retention setting,
-- never changed. `user_name` is the name at the time (NULL for anonymous visitors, 'local' in
-- local mode); `model_id` has no foreign key so entries outlive what they name.
CREATE TABLE activity (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    time TEXT NOT NULL,
    user_id INTEGER,
    user_name TEXT,
    address TEXT,
    agent TEXT NOT NULL DEFAULT '',
    action TEXT NOT NULL,
    model_id INTEGER,
    version INTEGER,
    detail TEXT
);
CREATE INDEX activity_time ON activity(time);
CREATE INDEX activity_model ON activity(model_id, id);
CREATE INDEX activity_user ON activity(user_id, id);
CREATE TRIGGER activity_append_only BEFORE UPDATE ON activity
BEGIN
    SELECT RAISE(ABORT, 'the activity log is append-only');
END;
