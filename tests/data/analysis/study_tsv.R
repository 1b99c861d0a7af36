# What the make_*datasets.R scripts share (source("study_tsv.R")): writing a simulated study in
# the study app's TSV layout, and reading a ratings file back as every test's R block reads it.
# read_ratings(file): ratings "n/a" are missing and left out, category is a factor.
read_ratings <- function(file) {
  d <- read.delim(file, na.strings = "n/a")
  d <- d[!is.na(d$rating), ]
  d$category <- factor(d$category)
  d
}
# write_study(d, file, na, drop): the table d with `na` ratings set to "n/a" and then `drop` rows
# left out, both drawn with sample(); written to `file` and read back with read_ratings.
write_study <- function(d, file, na = 0, drop = 0) {
  if (na > 0) d$rating[sample(nrow(d), na)] <- "n/a"
  if (drop > 0) d <- d[-sample(nrow(d), drop), ]
  write.table(d, file, sep = "\t", quote = FALSE, row.names = FALSE)
  read_ratings(file)
}
