# Writes the man page haze.1 with help2man: the synopsis from `haze --help`, the version from
# `haze --version`, then man/haze.h2m (description, examples) and each subcommand's own --help as
# a section, so the page says what the binary says. cmake -DHAZE=... -DHELP2MAN=... -DINCLUDE=...
# -DOUT=... -P haze_man.cmake
get_filename_component(dir "${OUT}" DIRECTORY)
file(MAKE_DIRECTORY "${dir}")
file(READ "${INCLUDE}" h2m)
foreach(cmd render info compare farm)
  execute_process(COMMAND "${HAZE}" ${cmd} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "haze ${cmd} --help failed (${rc})")
  endif()
  # roff: backslashes and lines starting with . or ' are escaped; the text is kept as written.
  string(REPLACE "\\" "\\e" help "${help}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" help "${help}")
  string(TOUPPER "${cmd}" title)
  string(APPEND h2m "\n[HAZE ${title}]\n.nf\n${help}.fi\n")
endforeach()
file(WRITE "${OUT}.h2m" "${h2m}")
execute_process(COMMAND "${HELP2MAN}" --no-info --no-discard-stderr --section=1
                        "--name=render OpenVDB volumes to OpenEXR images"
                        "--include=${OUT}.h2m" "--output=${OUT}" "${HAZE}"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "help2man failed (${rc})")
endif()
