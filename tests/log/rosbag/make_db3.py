#!/usr/bin/python3
"""Writes the sqlite3 storage of a rosbag2 bag from make_bags.mjs's message dump, with Python's
own sqlite3 module and rosbag2's db3 schema (rosbag2_storage_default_plugins, Humble): tables
`topics` (id, name, type, serialization_format, offered_qos_profiles) and `messages`
(id, topic_id, timestamp, data), the timestamp index, and the bag's metadata.yaml beside it.

    make_db3.py DUMP METADATA_YAML BAGDIR
"""
import json
import os
import shutil
import sqlite3
import struct
import sys


def main() -> None:
    dump, metadata, bag = sys.argv[1:4]
    os.makedirs(bag, exist_ok=True)
    db = os.path.join(bag, os.path.basename(bag) + "_0.db3")
    if os.path.exists(db):
        os.remove(db)
    with open(dump + ".topics.json") as f:
        topics = json.load(f)
    con = sqlite3.connect(db)
    con.executescript(
        """
        CREATE TABLE schema (schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
        INSERT INTO schema VALUES (3, 'humble');
        CREATE TABLE topics (id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                             serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
        CREATE TABLE messages (id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                               timestamp INTEGER NOT NULL, data BLOB NOT NULL);
        CREATE INDEX timestamp_idx ON messages (timestamp ASC);
        """
    )
    for i, (name, type_) in enumerate(topics):
        con.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr', '')", (i + 1, name, type_))
    with open(dump, "rb") as f:
        data = f.read()
    pos = 0
    rows = []
    while pos < len(data):
        topic, stamp, n = struct.unpack_from("<BQI", data, pos)
        pos += 13
        rows.append((topic + 1, stamp, data[pos:pos + n]))
        pos += n
    con.executemany("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)", rows)
    con.commit()
    con.close()
    shutil.copyfile(metadata, os.path.join(bag, "metadata.yaml"))


if __name__ == "__main__":
    main()
