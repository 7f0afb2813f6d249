# Writes a section-1 manual page from a program's --help (so the page says
# what the program says, never older), gzipped as Debian wants it:
#   cmake -DPROGRAM=... -DNAME=... -DSUMMARY=... -DSEE=... -DOUT=... [-DEMULATOR=...] -P manpage.cmake
# PROGRAM may be a list (e.g. "sh;path/to/script"); --help's stdout and
# stderr are both read, its exit status is not (a usage may exit 2).
execute_process(COMMAND ${EMULATOR} ${PROGRAM} --help OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(help "${out}${err}")
if(help STREQUAL "")
  message(FATAL_ERROR "manpage: ${PROGRAM} --help printed nothing")
endif()
# roff: a leading dot or quote would be a request; backslashes escape.
string(REPLACE "\\" "\\e" help "${help}")
string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" help "${help}")
string(TOUPPER "${NAME}" upper)
file(WRITE ${OUT}.tmp ".TH ${upper} 1 \"\" \"mien\" \"mien manual\"
.SH NAME
${NAME} \\- ${SUMMARY}
.SH DESCRIPTION
The usage, options and exit status as
.B ${NAME} --help
prints them.
.PP
.nf
${help}
.fi
.SH SEE ALSO
${SEE}
")
execute_process(COMMAND gzip -9nc ${OUT}.tmp OUTPUT_FILE ${OUT} COMMAND_ERROR_IS_FATAL ANY)
file(REMOVE ${OUT}.tmp)
