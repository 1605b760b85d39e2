# contact: no sources yet (see README.md)
