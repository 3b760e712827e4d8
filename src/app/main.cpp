// SPDX-License-Identifier: GPL-3.0-or-later
// dustgrow: grow cosmic dust aggregates by DEM collisions, measure them, run campaigns.
#include "commands.hpp"

#include "dustgrow/config.hpp"

#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
    using namespace dustgrow::app;
    CLI::App app{"dustgrow " DUSTGROW_VERSION
                 " - cosmic dust aggregates by soft-sphere DEM collisions"};
    app.set_version_flag("--version", std::string("dustgrow ") + DUSTGROW_VERSION + " (" +
                                          DUSTGROW_BUILD_FEATURES + ")");
    app.require_subcommand(1);
    std::vector<CommandAction> actions;
    actions.push_back(add_collide_command(app));
    actions.push_back(add_grow_command(app));
    actions.push_back(add_measure_command(app));
    actions.push_back(add_export_command(app));
    actions.push_back(add_campaign_command(app));
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        const std::vector<CLI::App*> used = app.get_subcommands();
        const std::string where =
            used.empty() ? "dustgrow" : "dustgrow " + used.front()->get_name();
        std::fprintf(stderr, "%s: %s (see %s --help)\n", where.c_str(), e.what(), where.c_str());
        return exit_bad_input;
    }
    for (const CommandAction& action : actions) {
        const int status = action();
        if (status >= 0) {
            return status;
        }
    }
    return exit_bad_input;
}
