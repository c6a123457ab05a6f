/*
 * Writes the Gwyddion text exports tests/fixtures/measured/gwyddion-export-german*.txt with
 * Gwyddion's own export module (asciiexport), in the language of the locale it runs in.
 *
 * A 5x4 field of 2.5 um x 2.0 um, lateral and value units metres, heights in nanometres with
 * one point of 1.499 um, titled "Höhe (vorwärts)", is exported with the informational header;
 * the last argument is "Use dot as decimal separator" (1) or the locale's separator (0).
 *
 * Build and run (Debian: gwyddion, libgwyddion20-dev, libgtk2.0-dev, libgtkglext1-dev,
 * libfftw3-dev, xvfb; a de_DE.UTF-8 locale made with `localedef -i de_DE -f UTF-8 de_DE.UTF-8`):
 *   gcc -o gwyddion-export-de scripts/gwyddion-export-de.c \
 *       $(pkg-config --cflags --libs gwyddion gtk+-2.0)
 *   Xvfb :77 & export DISPLAY=:77 LC_ALL=de_DE.UTF-8 HOME=$(mktemp -d)
 *   ./gwyddion-export-de gwyddion-export-german-comma.txt 0
 *   ./gwyddion-export-de gwyddion-export-german.txt 1
 */
#include <locale.h>
#include <stdio.h>
#include <stdlib.h>
#include <gtk/gtk.h>
#include <libgwyddion/gwyddion.h>
#include <libprocess/gwyprocess.h>
#include <libgwymodule/gwymodule.h>
#include <app/gwyapp.h>

int main(int argc, char **argv)
{
    GError *err = NULL;
    GwyContainer *data, *settings;
    GwyDataField *f;
    gint i, j, xres = 5, yres = 4;
    gdouble *d;

    setlocale(LC_ALL, "");
    gtk_init(&argc, &argv);
    gwy_app_init_i18n();
    if (!gwy_app_init_common(&err, "file", NULL)) {
        fprintf(stderr, "init: %s\n", err ? err->message : "?");
    }
    settings = gwy_app_settings_get();
    gwy_container_set_boolean_by_name(settings, "/module/asciiexport/decimal-dot", atoi(argv[2]));
    gwy_container_set_boolean_by_name(settings, "/module/asciiexport/add-comment", TRUE);
    gwy_container_set_int32_by_name(settings, "/module/asciiexport/precision", 5);
    f = gwy_data_field_new(xres, yres, 2.5e-6, 2.0e-6, FALSE);
    gwy_si_unit_set_from_string(gwy_data_field_get_si_unit_xy(f), "m");
    gwy_si_unit_set_from_string(gwy_data_field_get_si_unit_z(f), "m");
    d = gwy_data_field_get_data(f);
    for (i = 0; i < yres; i++)
        for (j = 0; j < xres; j++)
            d[i*xres + j] = 1e-9*(1.25*j - 2.5*i + 0.125*i*j) + (i == 3 && j == 4 ? 1.5e-6 : 0.0);
    data = gwy_container_new();
    gwy_container_set_object_by_name(data, "/0/data", f);
    gwy_container_set_const_string_by_name(data, "/0/data/title", "Höhe (vorwärts)");
    gwy_app_data_browser_add(data);
    gwy_app_data_browser_select_data_field(data, 0);
    if (!gwy_file_func_run_export("asciiexport", data, argv[1], GWY_RUN_NONINTERACTIVE, &err)) {
        fprintf(stderr, "save: %s\n", err ? err->message : "?");
        return 1;
    }
    return 0;
}
