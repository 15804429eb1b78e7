%YAML:1.0
 YAML:10
-f--
ormh_D
